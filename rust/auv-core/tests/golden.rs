//! Golden traces: every env x scenario x base controller x action mode, and the
//! standalone closed-loop runs, hashed bit for bit (`f64::to_bits`) against fixtures
//! recorded before the env skeleton refactor (commit 26ca8bb's behaviour).
//!
//! `cargo test -p auv-core --test golden` compares; `GOLDEN_RECORD=1 cargo test -p
//! auv-core --test golden` rewrites `tests/golden/*.txt`. Each fixture line is
//! `case field=hash ...`: a mismatch names the case and the first field that differs,
//! and a few raw values (as f64) help to see how far apart the traces are.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use auv_core::{depth, rov, EnvCore};

/// FNV-1a over 64-bit words.
#[derive(Clone, Copy)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn f(&mut self, v: f64) {
        self.word(v.to_bits());
    }
    fn fs(&mut self, v: &[f64]) {
        v.iter().for_each(|&x| self.f(x));
    }
}

/// Named hashes of one trace, in insertion order of first use.
#[derive(Default)]
struct Trace {
    order: Vec<String>,
    hashes: BTreeMap<String, Fnv>,
    raw: Vec<(String, f64)>,
}

impl Trace {
    fn h(&mut self, name: &str) -> &mut Fnv {
        if !self.hashes.contains_key(name) {
            self.order.push(name.to_string());
            self.hashes.insert(name.to_string(), Fnv::new());
        }
        self.hashes.get_mut(name).unwrap()
    }
    fn f(&mut self, name: &str, v: f64) {
        self.h(name).f(v);
    }
    fn fs(&mut self, name: &str, v: &[f64]) {
        self.h(name).fs(v);
    }
    fn w(&mut self, name: &str, v: u64) {
        self.h(name).word(v);
    }
    fn raw(&mut self, name: &str, v: f64) {
        self.raw.push((name.to_string(), v));
    }
    fn line(&self, case: &str) -> String {
        let mut s = case.to_string();
        for k in &self.order {
            let _ = write!(s, " {k}={:016x}", self.hashes[k].0);
        }
        for (k, v) in &self.raw {
            let _ = write!(s, " raw:{k}={v:e}");
        }
        s
    }
}

/// Deterministic actions: splitmix64, mapped to [-1.25, 1.25] so clipping is exercised.
struct Actions(u64);

impl Actions {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((z >> 11) as f64 / (1u64 << 53) as f64) * 2.5 - 1.25
    }
}

const STEPS: usize = 200;
const EPISODE_CAP: u64 = 100;

fn termination_code(s: Option<&str>) -> u64 {
    s.map_or(0, |s| {
        s.bytes()
            .fold(7u64, |h, b| h.wrapping_mul(31).wrapping_add(u64::from(b)))
    })
}

/// Runs `STEPS` steps of `env`, resetting (seed first, then `None`) whenever an episode
/// ends or reaches `EPISODE_CAP` steps; `info` hashes every info field.
fn run_env<E: EnvCore>(env: &mut E, seed: u64, tr: &mut Trace, info: impl Fn(&mut Trace, &E::Info)) {
    let mut obs = vec![0.0; env.observation_dim()];
    let mut actions = Actions(seed ^ 0x5eed);
    let i = env.reset(Some(seed), &mut obs).unwrap();
    info(tr, i);
    tr.fs("obs", &obs);
    let mut in_episode = 0;
    let mut episodes = 1;
    for k in 0..STEPS {
        let a: Vec<f64> = (0..env.action_dim()).map(|_| actions.next()).collect();
        let (out, i) = env.step(&a, &mut obs).unwrap();
        info(tr, i);
        tr.fs("obs", &obs);
        tr.f("reward", out.reward);
        tr.w("flags", u64::from(out.terminated) | (u64::from(out.truncated) << 1));
        in_episode += 1;
        if k == 0 {
            tr.raw("reward0", out.reward);
        }
        if out.terminated || out.truncated || in_episode >= EPISODE_CAP {
            if k + 1 < STEPS {
                let i = env.reset(None, &mut obs).unwrap();
                info(tr, i);
                tr.fs("obs", &obs);
                episodes += 1;
            }
            in_episode = 0;
        }
    }
    tr.raw("obs0", obs[0]);
    tr.w("episodes", episodes);
}

fn depth_info(tr: &mut Trace, i: &depth::DepthInfo) {
    tr.f("time", i.time);
    tr.f("depth", i.task.depth);
    tr.f("depth_ref", i.task.depth_ref);
    tr.f("pitch", i.task.pitch);
    tr.fs("state", &i.task.state);
    tr.fs("tau_command", &i.last.command);
    tr.fs("tau_applied", &i.last.tau_applied);
    tr.fs("disturbance", i.disturbance());
    tr.f("command_tv", i.command_tv);
    tr.f("dead_band_fraction", i.dead_band_fraction);
    tr.fs("base_command", &i.task.base.total);
    tr.fs("base_computed_torque", &i.task.base.computed_torque);
    tr.f("base_y_f", i.task.base.y_f);
    tr.fs("base_tau_f", &i.task.base.tau_f);
    tr.fs("base_b_minus_hat", &i.task.base.b_minus_hat);
    tr.fs("base_b_plus_hat", &i.task.base.b_plus_hat);
    tr.w("termination", termination_code(i.termination.map(|t| t.as_str())));
    tr.w("episode_seed", i.episode_seed);
}

fn rov_info(tr: &mut Trace, i: &rov::RovInfo) {
    tr.f("time", i.time);
    tr.fs("pose", &i.task.pose);
    tr.fs("pose_ref", &i.task.pose_ref);
    tr.fs("state", &i.task.state);
    tr.fs("tau_command", &i.last.tau_command);
    tr.fs("thrust_command", &i.last.thrust_command);
    tr.fs("thrust_applied", &i.last.thrust_applied);
    tr.fs("disturbance", i.disturbance());
    tr.f("command_tv", i.command_tv);
    tr.f("dead_band_fraction", i.dead_band_fraction);
    tr.fs("base_command", &i.task.base.total);
    tr.fs("base_model", &i.task.base.model);
    tr.fs("base_fuzzy", &i.task.base.fuzzy);
    tr.fs("base_switching", &i.task.base.switching);
    tr.fs("base_gain", &i.task.base.gain);
    tr.fs("base_s", &i.task.base.s);
    tr.w("termination", termination_code(i.termination.map(|t| t.as_str())));
    tr.w("episode_seed", i.episode_seed);
}

fn depth_lines() -> Vec<String> {
    let mut lines = Vec::new();
    for scenario in ["paper", "randomized"] {
        for base in ["none", "ct", "ct-aftc", "ct-dzc", "ct-aftc-dzc"] {
            let modes: &[&str] = if base == "none" {
                &["force"]
            } else {
                &["force", "reference"]
            };
            for mode in modes {
                let json = format!(r#"{{"base_controller": "{base}", "residual_mode": "{mode}"}}"#);
                let cfg = depth::resolve_config(scenario, &json).unwrap();
                let mut env = depth::DepthEnv::new(cfg).unwrap();
                let mut tr = Trace::default();
                run_env(&mut env, 17, &mut tr, depth_info);
                lines.push(tr.line(&format!("env/{scenario}/{base}/{mode}")));
            }
        }
    }
    for base in ["ct", "ct-aftc", "ct-dzc", "ct-aftc-dzc"] {
        let cfg = depth::resolve_config("paper", &format!(r#"{{"base_controller": "{base}"}}"#)).unwrap();
        let samples = depth::simulate(&cfg, 5, 3000).unwrap();
        let mut tr = Trace::default();
        for s in &samples {
            tr.f("time", s.time);
            tr.fs("state", &s.state);
            tr.f("depth_ref", s.depth_ref);
            tr.fs("command", &s.record.command);
            tr.fs("tau_applied", &s.record.tau_applied);
            tr.fs("disturbance", &s.record.disturbance);
            tr.f("command_change", s.record.command_change);
            tr.w("channels_in_band", u64::from(s.record.channels_in_band));
            tr.fs("terms", &s.terms.total);
            tr.fs("terms_ct", &s.terms.computed_torque);
            tr.f("terms_y_f", s.terms.y_f);
            tr.fs("terms_tau_f", &s.terms.tau_f);
            tr.fs("terms_b_hat", &s.terms.b_minus_hat);
            tr.fs("terms_b_hat", &s.terms.b_plus_hat);
        }
        tr.w("len", samples.len() as u64);
        if let Some(s) = samples.last() {
            tr.raw("z_end", s.state[1]);
        }
        lines.push(tr.line(&format!("simulate/paper/{base}")));
    }
    // The gains mode (added after the skeleton refactor, recorded before the gains
    // schedule moved to Task::begin_agent_step).
    for scenario in ["paper", "randomized"] {
        for base in ["ct", "ct-aftc-dzc"] {
            let json = format!(r#"{{"base_controller": "{base}", "action_mode": "gains"}}"#);
            let mut env = depth::DepthEnv::new(depth::resolve_config(scenario, &json).unwrap()).unwrap();
            let mut tr = Trace::default();
            run_env(&mut env, 17, &mut tr, depth_info);
            lines.push(tr.line(&format!("env/{scenario}/{base}/gains")));
        }
    }
    lines
}

fn rov_lines() -> Vec<String> {
    let mut lines = Vec::new();
    for scenario in ["case1", "case2", "randomized"] {
        for base in ["none", "smc", "afsmc"] {
            for mode in ["force", "thrusters"] {
                let json = format!(r#"{{"base_controller": "{base}", "action_mode": "{mode}"}}"#);
                let cfg = rov::resolve_config(scenario, &json).unwrap();
                let mut env = rov::RovEnv::new(cfg).unwrap();
                let mut tr = Trace::default();
                run_env(&mut env, 23, &mut tr, rov_info);
                lines.push(tr.line(&format!("env/{scenario}/{base}/{mode}")));
            }
        }
    }
    for scenario in ["case1", "case2"] {
        for base in ["smc", "afsmc"] {
            for mode in ["force", "thrusters"] {
                let json = format!(r#"{{"base_controller": "{base}", "action_mode": "{mode}"}}"#);
                let cfg = rov::resolve_config(scenario, &json).unwrap();
                let samples = rov::simulate(&cfg, 5, 3000).unwrap();
                let mut tr = Trace::default();
                for s in &samples {
                    tr.f("time", s.time);
                    tr.fs("state", &s.state);
                    tr.fs("pose_ref", &s.pose_ref);
                    tr.fs("tau_command", &s.record.tau_command);
                    tr.fs("thrust_command", &s.record.thrust_command);
                    tr.fs("thrust_applied", &s.record.thrust_applied);
                    tr.fs("tau_applied", &s.record.tau_applied);
                    tr.fs("disturbance", &s.record.disturbance);
                    tr.f("command_change", s.record.command_change);
                    tr.w("channels_in_band", u64::from(s.record.channels_in_band));
                    tr.fs("terms", &s.terms.total);
                    tr.fs("terms_model", &s.terms.model);
                    tr.fs("terms_fuzzy", &s.terms.fuzzy);
                    tr.fs("terms_switching", &s.terms.switching);
                    tr.fs("terms_gain", &s.terms.gain);
                    tr.fs("terms_s", &s.terms.s);
                }
                tr.w("len", samples.len() as u64);
                if let Some(s) = samples.last() {
                    tr.raw("x_end", s.state[0]);
                }
                lines.push(tr.line(&format!("simulate/{scenario}/{base}/{mode}")));
            }
        }
    }
    // The gains mode (added after the skeleton refactor, recorded before the gains
    // schedule moved to Task::begin_agent_step).
    for scenario in ["case1", "randomized"] {
        for base in ["smc", "afsmc"] {
            let json = format!(r#"{{"base_controller": "{base}", "action_mode": "gains"}}"#);
            let mut env = rov::RovEnv::new(rov::resolve_config(scenario, &json).unwrap()).unwrap();
            let mut tr = Trace::default();
            run_env(&mut env, 23, &mut tr, rov_info);
            lines.push(tr.line(&format!("env/{scenario}/{base}/gains")));
        }
    }
    lines
}

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

fn check(name: &str, lines: Vec<String>) {
    let path = fixture(name);
    if std::env::var_os("GOLDEN_RECORD").is_some() {
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}; record it with GOLDEN_RECORD=1", path.display()));
    let expected: Vec<&str> = text.lines().collect();
    let mut failures = Vec::new();
    for (got, want) in lines.iter().zip(&expected) {
        if got == want {
            continue;
        }
        let case = got.split(' ').next().unwrap_or("?");
        let pairs = |s: &str| s.split(' ').skip(1).map(str::to_string).collect::<Vec<_>>();
        let (g, w) = (pairs(got), pairs(want));
        let first = g.iter().zip(&w).find(|(a, b)| a != b);
        failures.push(format!(
            "{case}: first differing field {:?} (got {:?})\n  want: {want}\n  got:  {got}",
            first.map(|f| f.1),
            first.map(|f| f.0)
        ));
    }
    if lines.len() != expected.len() {
        failures.push(format!("{} cases, fixture has {}", lines.len(), expected.len()));
    }
    assert!(
        failures.is_empty(),
        "{name}: {} golden case(s) changed (bit-identity lost):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn depth_traces_match_the_golden_fixtures() {
    check("depth.txt", depth_lines());
}

#[test]
fn rov_traces_match_the_golden_fixtures() {
    check("rov.txt", rov_lines());
}
