//! Storm beside the one-off ȳ query: stormpy through `xtask/storm_bench.py` on the DRN of
//! the same chain.

use super::setup::bench_product;
use super::*;
use std::time::Instant;

/// stormpy's version through `python`, or why it does not run.
pub(super) fn storm_version(python: &str) -> Result<String, String> {
    let out = std::process::Command::new(python)
        .args(["-c", "import stormpy; print(stormpy.__version__)"])
        .output()
        .map_err(|e| format!("{python} does not run ({e})"))?;
    if !out.status.success() {
        return Err(format!(
            "stormpy is not installed for {python} (`pip install stormpy==2.0.0`, then `--python` the interpreter)"
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// How long Storm may take on one size.
const STORM_LIMIT: std::time::Duration = std::time::Duration::from_secs(1200);

/// Storm on the uniform policy's chain of size `n` (written as DRN to a temporary
/// directory), against our ȳ `y` of the same states.
pub(super) fn run_storm(python: &str, n: usize, y: &[f64]) -> anyhow::Result<Storm> {
    let product = bench_product(n)?;
    let pi = mdp::drn::uniform_policy(&product);
    let dir = tempfile::tempdir().context("making a temporary directory")?;
    let drn = dir.path().join("chain.drn");
    let chain = mdp::drn::InducedChain::new(&product, &pi)?;
    app::files::write_with(&drn, |out| chain.write_drn(out))?;
    drop(product);
    let out = dir.path().join("storm.json");
    let script = crate::workspace_root().join("xtask/storm_bench.py");
    let mut child = std::process::Command::new(python)
        .arg(&script)
        .arg(&drn)
        .arg("3")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .with_context(|| format!("running {python} {}", script.display()))?;
    let t = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        if t.elapsed() > STORM_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            bail!("Storm took over {} s on N = {n}", STORM_LIMIT.as_secs());
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    if !status.success() {
        let mut err = String::new();
        if let Some(mut e) = child.stderr.take() {
            let _ = std::io::Read::read_to_string(&mut e, &mut err);
        }
        bail!("Storm failed on N = {n} ({status}): {err}");
    }
    #[derive(serde::Deserialize)]
    struct Out {
        states: usize,
        build_s: f64,
        check_s: f64,
        peak_bytes: f64,
        base_bytes: f64,
        y: Vec<f64>,
    }
    let text =
        std::fs::read_to_string(&out).with_context(|| format!("reading {}", out.display()))?;
    let o: Out = serde_json::from_str(&text).context("reading Storm's output")?;
    if o.states != y.len() {
        bail!("Storm has {} states for N = {n}, we have {}", o.states, y.len());
    }
    let max_diff = o.y.iter().zip(y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    Ok(Storm {
        build_s: o.build_s,
        check_s: o.check_s,
        mem: o.peak_bytes,
        base_mem: o.base_bytes,
        max_diff,
    })
}
