//! Hostile policy exports: the shipped PPO fixture with its manifest or its
//! safetensors bytes mutated (truncation, bit flips, a huge header size, wrong dtypes
//! and shapes, NaN and infinite weights, layers that do not chain, edited values,
//! types and keys). Each must load into a policy that acts finitely, or fail with
//! `CoreError::Policy` naming the file: never a panic. `AUV_EXPORT_FUZZ_CASES` sets
//! the cases per mutation kind (the CI budget below; RELIABILITY.md has the long run).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::print_stdout)]

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use auv_core::policy::MlpPolicy;
use auv_core::CoreError;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/ppo-residual-s0")
}

fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("auv-export-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The safetensors file split into its header JSON and its data.
fn split(bytes: &[u8]) -> (Value, Vec<u8>) {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    (
        serde_json::from_slice(&bytes[8..8 + n]).unwrap(),
        bytes[8 + n..].to_vec(),
    )
}

fn join(header: &Value, data: &[u8]) -> Vec<u8> {
    let h = header.to_string().into_bytes();
    let mut out = (h.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(&h);
    out.extend_from_slice(data);
    out
}

/// One node of `v` changed: a number, a type, a length or a key.
fn mutate_json(v: &mut Value, rng: &mut ChaCha8Rng) {
    let mut nodes = Vec::new();
    collect(v, String::new(), &mut nodes);
    let path = nodes[rng.random_range(0..nodes.len())].clone();
    let node = v.pointer_mut(&path).unwrap();
    let nasty = [
        Value::from(0),
        Value::from(-1),
        Value::from(u64::MAX),
        Value::from(1e300),
        Value::from(1_000_000_000_000u64),
        Value::from("F16"),
        Value::from("I64"),
        Value::Null,
        Value::Bool(true),
        Value::from(Vec::<Value>::new()),
    ];
    *node = match node.take() {
        Value::Number(n) if rng.random_bool(0.5) => {
            Value::from(n.as_f64().unwrap_or(0.0) * rng.random_range(-3.0..3.0))
        }
        Value::Number(n) if rng.random_bool(0.5) => {
            Value::from(n.as_u64().unwrap_or(1).wrapping_add(rng.random_range(1..40)))
        }
        Value::Array(mut a) if rng.random_bool(0.5) => {
            if rng.random_bool(0.5) {
                a.pop();
            } else if let Some(last) = a.last().cloned() {
                a.push(last);
            }
            Value::Array(a)
        }
        Value::Object(mut m) if rng.random_bool(0.5) && !m.is_empty() => {
            let k = m.keys().nth(rng.random_range(0..m.len())).cloned().unwrap();
            m.remove(&k);
            Value::Object(m)
        }
        _ => nasty[rng.random_range(0..nasty.len())].clone(),
    };
}

fn collect(v: &Value, path: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => m.iter().for_each(|(k, x)| collect(x, format!("{path}/{k}"), out)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| collect(x, format!("{path}/{i}"), out)),
        _ => {}
    }
    if !path.is_empty() {
        out.push(path);
    }
}

#[derive(Debug, Default)]
struct Tally {
    cases: usize,
    loaded: usize,
    refused: usize,
    panics: usize,
    non_finite: usize,
    wrong_error: usize,
}

/// Writes `manifest` and `weights` as an export, loads it and acts on a few
/// observations, counting what happened.
fn try_export(dir: &Path, manifest: &[u8], weights: &[u8], obs: &[Vec<f64>], tally: &mut Tally) {
    std::fs::write(dir.join("policy.json"), manifest).unwrap();
    std::fs::write(dir.join("policy.safetensors"), weights).unwrap();
    tally.cases += 1;
    let run = catch_unwind(AssertUnwindSafe(|| match MlpPolicy::load(dir) {
        Err(CoreError::Policy { file, .. }) if !file.is_empty() => (1, 0, 0),
        Err(_) => (0, 0, 1),
        Ok(mut p) => {
            let mut action = vec![0.0; p.action_dim()];
            let mut bad = 0;
            for o in obs {
                let o: Vec<f64> = o.iter().cycle().take(p.observation_dim()).copied().collect();
                match p.act(&o, &mut action) {
                    Ok(()) => bad += usize::from(action.iter().any(|a| !a.is_finite())),
                    Err(_) => bad += 1,
                }
            }
            (0, bad, 0)
        }
    }));
    match run {
        Ok((1, _, _)) => tally.refused += 1,
        Ok((_, bad, wrong)) => {
            tally.loaded += usize::from(wrong == 0);
            tally.non_finite += bad;
            tally.wrong_error += wrong;
        }
        Err(_) => tally.panics += 1,
    }
}

#[test]
fn hostile_exports_load_finitely_or_are_refused_naming_the_file() {
    let cases: usize = std::env::var("AUV_EXPORT_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(40);
    let manifest = std::fs::read(fixture().join("policy.json")).unwrap();
    let weights = std::fs::read(fixture().join("policy.safetensors")).unwrap();
    let manifest_json: Value = serde_json::from_slice(&manifest).unwrap();
    let (header, data) = split(&weights);
    let dir = scratch();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let obs: Vec<Vec<f64>> = vec![vec![0.0; 4], vec![1e6, -1e6, 3.0, -0.5], vec![-2.0, 0.25, 7.0, 1e-300]];
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut tally = Tally::default();
    // The untouched fixture loads and acts.
    try_export(&dir, &manifest, &weights, &obs, &mut tally);
    assert_eq!((tally.loaded, tally.non_finite), (1, 0), "{tally:?}");
    for _ in 0..cases {
        // Truncated weights and truncated manifests.
        let cut = rng.random_range(0..weights.len());
        try_export(&dir, &manifest, &weights[..cut], &obs, &mut tally);
        let cut = rng.random_range(0..manifest.len());
        try_export(&dir, &manifest[..cut], &weights, &obs, &mut tally);
        // Bit flips anywhere in the weights file.
        let mut flipped = weights.clone();
        for _ in 0..rng.random_range(1..4) {
            let i = rng.random_range(0..flipped.len());
            flipped[i] ^= 1 << rng.random_range(0..8);
        }
        try_export(&dir, &manifest, &flipped, &obs, &mut tally);
        // A header size far past the file (or the safetensors limit).
        let mut huge = weights.clone();
        let n = [u64::MAX, 1 << 40, weights.len() as u64, 100_000_001][rng.random_range(0..4)];
        huge[..8].copy_from_slice(&n.to_le_bytes());
        try_export(&dir, &manifest, &huge, &obs, &mut tally);
        // Header edits: dtypes, shapes, offsets, tensors dropped or added.
        let mut h = header.clone();
        mutate_json(&mut h, &mut rng);
        try_export(&dir, &manifest, &join(&h, &data), &obs, &mut tally);
        // NaN and infinite weights (f32 data).
        let mut d = data.clone();
        let i = rng.random_range(0..d.len() / 4) * 4;
        let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX][rng.random_range(0..4)];
        d[i..i + 4].copy_from_slice(&bad.to_le_bytes());
        try_export(&dir, &manifest, &join(&header, &d), &obs, &mut tally);
        // Manifest edits: values, types, lengths, keys (layers that do not chain among them).
        let mut m = manifest_json.clone();
        for _ in 0..rng.random_range(1..3) {
            mutate_json(&mut m, &mut rng);
        }
        try_export(&dir, m.to_string().as_bytes(), &weights, &obs, &mut tally);
    }
    std::panic::set_hook(hook);
    std::fs::remove_dir_all(&dir).ok();
    println!("export fuzz: {tally:?}");
    assert_eq!(
        (tally.panics, tally.non_finite, tally.wrong_error),
        (0, 0, 0),
        "{tally:?}"
    );
    assert!(tally.refused > tally.cases / 2, "{tally:?}");
}

#[test]
fn an_oversized_manifest_is_refused_before_it_is_read() {
    let dir = scratch().join("big");
    std::fs::create_dir_all(&dir).unwrap();
    // A sparse 64 MiB file: refused by its size, not parsed.
    let f = std::fs::File::create(dir.join("policy.json")).unwrap();
    f.set_len(64 << 20).unwrap();
    match MlpPolicy::load(&dir) {
        Err(CoreError::Policy { field, reason, .. }) => {
            assert_eq!(field, "<file>");
            assert!(reason.contains("MiB"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).ok();
}
