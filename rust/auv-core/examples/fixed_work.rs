//! A fixed amount of work for instruction counts, which unlike times do not depend on
//! what else the machine runs: `cargo build --release --example fixed_work`, then
//! `valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/fixed_work CASE STEPS`
//! at STEPS and 2 STEPS, differenced (BENCHMARKS.md, "Written once"). CASE: depth-none,
//! depth-ct, v1-ct, rov-none, rov-afsmc, batch-depth-none, batch-depth-ct, batch-v1-none,
//! batch-v1-ct, batch-rov-none, batch-rov-afsmc, scalar-rov-none; and with the sea
//! (the scalar path): v1-ct-waves, v1-ct-current, rov-afsmc-current.

// An example is never reached from Python: failing loudly on a broken setup is right here.
#![allow(clippy::unwrap_used, clippy::print_stdout)]
use auv_core::batch::{AutoresetMode, Batch};
use auv_core::depth::{DepthConfig, DepthEnv, Scenario};
use auv_core::rov::{self, RovEnv};
use auv_core::sim::simd::Kernel;
use auv_core::vehicles::remus::control::BaseController;
use auv_core::EnvCore;

fn depth(base: BaseController) -> DepthEnv {
    let mut cfg = DepthConfig::preset(Scenario::Paper);
    cfg.base_controller = base;
    cfg.episode_time = 1e6;
    DepthEnv::new(cfg).unwrap()
}
fn depth_v1(base: &str) -> DepthEnv {
    depth_v1_with(base, "")
}
/// `AUVDepth-v1` under `base` with the extra config keys `extra` (", key: value...").
fn depth_v1_with(base: &str, extra: &str) -> DepthEnv {
    let cfg = auv_core::depth::resolve_config(
        "benchmark",
        &format!(r#"{{"base_controller": "{base}", "episode_time": 1e6{extra}}}"#),
    )
    .unwrap();
    DepthEnv::new(cfg).unwrap()
}
fn rov_env(name: &str) -> RovEnv {
    rov_env_with(name, "")
}
fn rov_env_with(name: &str, extra: &str) -> RovEnv {
    let cfg = rov::resolve_config(
        "case1",
        &format!(r#"{{"base_controller": "{name}", "episode_time": 1e6{extra}}}"#),
    )
    .unwrap();
    RovEnv::new(cfg).unwrap()
}
const WAVES: &str = r#", "sea": {"waves": {"enabled": true}}"#;
const CURRENT: &str = r#", "sea": {"current": {"enabled": true}}"#;
fn single<E: EnvCore>(mut env: E, steps: usize, a: &[f64]) -> f64 {
    let mut obs = vec![0.0; env.observation_dim()];
    env.reset(Some(0), &mut obs).unwrap();
    for _ in 0..steps {
        let ended = match env.step(a, &mut obs) {
            Ok((out, _)) => out.terminated || out.truncated,
            Err(_) => true,
        };
        if ended {
            env.reset(None, &mut obs).unwrap();
        }
    }
    obs[0]
}
fn batch<E: EnvCore + Clone + Send + Sync>(env: E, steps: usize, a: usize, lanes: bool) -> f64 {
    let n = 64;
    let mut b = Batch::new(env, n, AutoresetMode::NextStep, None, 1).unwrap();
    b.set_kernel(if lanes { Some(Kernel::detect()) } else { None });
    b.reset(&(0..n as u64).map(Some).collect::<Vec<_>>(), None).unwrap();
    let zeros = vec![0.0; n * a];
    for _ in 0..steps {
        b.step(&zeros).unwrap();
    }
    0.0
}
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(case), Some(Ok(steps))) = (args.get(1), args.get(2).map(|s| s.parse::<usize>())) else {
        eprintln!("usage: fixed_work CASE STEPS");
        std::process::exit(2);
    };
    let r = match case.as_str() {
        "depth-none" => single(depth(BaseController::None), steps, &[0.0; 3]),
        "depth-ct" => single(depth(BaseController::CtAftcDzc), steps, &[0.0; 3]),
        "rov-none" => single(rov_env("none"), steps, &[0.0; 4]),
        "v1-ct" => single(depth_v1("ct-aftc-dzc"), steps, &[0.0; 3]),
        "v1-ct-waves" => single(depth_v1_with("ct-aftc-dzc", WAVES), steps, &[0.0; 3]),
        "v1-ct-current" => single(depth_v1_with("ct-aftc-dzc", CURRENT), steps, &[0.0; 3]),
        "rov-afsmc-current" => single(rov_env_with("afsmc", CURRENT), steps, &[0.0; 4]),
        "batch-v1-ct" => batch(depth_v1("ct-aftc-dzc"), steps, 3, true),
        "batch-v1-none" => batch(depth_v1("none"), steps, 3, true),
        "rov-afsmc" => single(rov_env("afsmc"), steps, &[0.0; 4]),
        "batch-depth-none" => batch(depth(BaseController::None), steps, 3, true),
        "batch-depth-ct" => batch(depth(BaseController::CtAftcDzc), steps, 3, true),
        "batch-rov-none" => batch(rov_env("none"), steps, 4, true),
        "batch-rov-afsmc" => batch(rov_env("afsmc"), steps, 4, true),
        "scalar-rov-none" => batch(rov_env("none"), steps, 4, false),
        _ => {
            eprintln!("unknown case {case:?}");
            std::process::exit(2);
        }
    };
    println!("{r}");
}
