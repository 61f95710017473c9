//! The sweep through a real Slurm (tests/slurm/run.sh: a one-node cluster on this machine, a
//! 12-cell job array, its table compared byte for byte with the serial run's, a failed cell
//! listed and rerun alone). It needs root and starts daemons, so it runs only where
//! INFLUENCE_SIM_SLURM=1 (CI sets it and installs Slurm); elsewhere run the script by hand.

#[test]
fn a_sweep_through_a_real_slurm_equals_the_serial_run() {
    if std::env::var("INFLUENCE_SIM_SLURM").as_deref() != Ok("1") {
        eprintln!("skipped: set INFLUENCE_SIM_SLURM=1 (as root) to run tests/slurm/run.sh");
        return;
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/slurm/run.sh");
    let out = std::process::Command::new("bash")
        .arg(script)
        .env("INFLUENCE_SIM_BIN", env!("CARGO_BIN_EXE_influence-sim"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "tests/slurm/run.sh failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("all Slurm checks passed"), "{stdout}");
}
