//! Sweeps end to end with the real binary: plan tests/sweep/sim1_small.toml (3 seeds x 2 human
//! specs, 2 shards each), run its cells one by one as a shell loop or a job array would, and
//! collect; the table equals that of the same sweep run with `--missing`, its merged shards equal
//! a whole `simulate` run, and a failed or killed cell is listed with its command and rerun
//! alone. tests/slurm/run.sh (sweep_slurm.rs) runs the same sweep through a real Slurm.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_influence-sim"))
}

fn sweep_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/sweep/sim1_small.toml")
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn plan(dir: &Path) {
    ok(&["sweep", "plan", s(&sweep_file()), "--out", s(dir)]);
}

#[test]
fn cells_run_one_by_one_collect_to_the_table_of_a_serial_run() {
    let tmp = tempfile::tempdir().unwrap();
    let (loop_dir, serial_dir) = (tmp.path().join("loop"), tmp.path().join("serial"));
    plan(&loop_dir);
    plan(&serial_dir);
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(loop_dir.join("plan.json")).unwrap())
            .unwrap();
    assert_eq!(plan["cells"], 12);
    assert_eq!(plan["columns"], serde_json::json!(["human", "seed"]));
    // Backwards, as an array's tasks may finish in any order.
    for n in (0..12).rev() {
        ok(&["sweep", "run", s(&loop_dir), "--cell", &n.to_string()]);
    }
    ok(&["sweep", "run", s(&serial_dir), "--missing"]);
    ok(&["sweep", "collect", s(&loop_dir)]);
    ok(&["sweep", "collect", s(&serial_dir)]);
    let table = std::fs::read_to_string(loop_dir.join("sweep.csv")).unwrap();
    assert_eq!(
        table,
        std::fs::read_to_string(serial_dir.join("sweep.csv")).unwrap()
    );
    let header = table.lines().next().unwrap();
    assert_eq!(
        header,
        "point,human,seed,environment,method,measure,n,mean,se,t,df,p"
    );
    // 6 points x (2 methods + 1 comparison) x 4 measures.
    assert_eq!(table.lines().count(), 1 + 6 * 3 * 4);
    for png in ["human.png", "seed.png"] {
        assert!(loop_dir.join("plots").join(png).is_file(), "{png}");
    }

    // Point 3 (the second spec, seed 1): its merged shards equal one whole simulate run.
    let whole = tmp.path().join("whole");
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("humans/role_switching_anytime.toml");
    ok(&[
        "simulate",
        "sim1",
        "--humans",
        "2",
        "--interactions",
        "6",
        "--human",
        s(&spec),
        "--seed",
        "1",
        "--quiet",
        "--out",
        s(&whole),
    ]);
    let lane = |text: &str, method: &str| -> String {
        text.lines()
            .find(|l| {
                l.contains("role_switching_anytime.toml,1,")
                    && l.contains(&format!(",{method},lane_progress,"))
            })
            .unwrap_or_else(|| panic!("no {method} row"))
            .split(',')
            .nth(7)
            .unwrap()
            .to_string()
    };
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(whole.join("summary.json")).unwrap())
            .unwrap();
    // The merged interactions are the whole run's, byte for byte; the table's means are its
    // summary's (to serde_json's parsing precision: it may miss the last bit).
    assert_eq!(
        std::fs::read_to_string(loop_dir.join("points/0003/interactions.csv")).unwrap(),
        std::fs::read_to_string(whole.join("interactions.csv")).unwrap()
    );
    for method in ["unified", "stackelberg"] {
        let whole_mean =
            summary["environments"]["highway"]["methods"][method]["lane_progress"]["mean"]
                .as_f64()
                .unwrap();
        let table_mean: f64 = lane(&table, method).parse().unwrap();
        assert!(
            (table_mean - whole_mean).abs() <= 1e-12 * whole_mean.abs(),
            "{method}: {table_mean} vs {whole_mean}"
        );
    }
    // The two specs differ somewhere (the table is not one run repeated).
    assert_ne!(
        lane(&table, "unified"),
        table
            .lines()
            .find(|l| l.contains("role_switching.toml,1,") && l.contains(",unified,lane_progress,"))
            .unwrap()
            .split(',')
            .nth(7)
            .unwrap()
    );
}

#[test]
fn a_failed_or_killed_cell_is_listed_with_its_command_and_rerun_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    plan(&dir);
    ok(&["sweep", "run", s(&dir), "--missing"]);
    ok(&["sweep", "collect", s(&dir)]);
    let good = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();

    // Cell 5 was killed (its status never written); cell 2's command fails.
    let cell = |n: usize| dir.join(format!("cells/{n:04}"));
    std::fs::remove_file(cell(5).join("status.json")).unwrap();
    let run_json = cell(2).join("run.json");
    let original = std::fs::read_to_string(&run_json).unwrap();
    let mut broken: serde_json::Value = serde_json::from_str(&original).unwrap();
    let argv = broken["argv"].as_array_mut().unwrap();
    let i = argv.iter().position(|a| a == "--human").unwrap();
    argv[i + 1] = "/nonexistent/spec.toml".into();
    std::fs::write(&run_json, broken.to_string()).unwrap();
    let out = run(&["sweep", "run", s(&dir), "--cell", "2"]);
    assert_eq!(out.status.code(), Some(1), "a failed cell exits non-zero");

    let out = run(&["sweep", "collect", s(&dir)]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("2 of 12 cells"), "{err}");
    assert!(
        err.contains("cell 2: failed: cannot read the human spec"),
        "{err}"
    );
    assert!(err.contains("cell 5: not finished"), "{err}");
    assert!(
        err.contains(&format!("sweep run {} --cell 5", dir.display())),
        "{err}"
    );
    assert!(
        err.contains("influence-sim simulate sim1"),
        "the cell's command: {err}"
    );

    // Only the unfinished cells go into a resubmission.
    let script = ok(&[
        "sweep",
        "slurm",
        s(&dir),
        "--missing",
        "--cpus",
        "2",
        "--mem",
        "2G",
    ]);
    assert!(script.contains("#SBATCH --array=0-1\n"), "{script}");
    assert!(script.contains("cells=(2 5)\n"), "{script}");
    assert!(script.contains("#SBATCH --cpus-per-task=2\n"), "{script}");
    assert!(script.contains("#SBATCH --mem=2G\n"), "{script}");
    assert!(script.contains("sweep run"), "{script}");

    std::fs::write(&run_json, original).unwrap();
    let rerun = ok(&["sweep", "run", s(&dir), "--missing"]);
    let statuses: Vec<&str> = rerun
        .lines()
        .filter(|l| l.starts_with("{\"cell\""))
        .collect();
    assert_eq!(statuses.len(), 2, "only cells 2 and 5 ran again: {rerun}");
    ok(&["sweep", "collect", s(&dir)]);
    assert_eq!(
        std::fs::read_to_string(dir.join("sweep.csv")).unwrap(),
        good
    );
}

#[test]
fn bad_sweep_files_are_clear_errors_before_anything_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        (
            "command = \"simulate sim3\"\n[grid]\nseed = [1]\n",
            "expected one of",
        ),
        ("command = \"simulate sim1\"\n", "[grid] is empty"),
        (
            "command = \"simulate sim1\"\n[grid]\nseed = []\n",
            "non-empty list",
        ),
        (
            "command = \"simulate sim1\"\n[grid]\nout = [\"a\"]\n",
            "sets --out itself",
        ),
        (
            "command = \"simulate sim1\"\n[grid]\nsede = [1, 2]\n",
            "unexpected argument '--sede'",
        ),
        (
            "command = \"simulate sim1\"\n[fixed]\nseed = 1\n[grid]\nseed = [1, 2]\n",
            "both fixed and swept",
        ),
        (
            "command = \"simulate sim1\"\n[grid.param]\nbogus = [1, 2]\n",
            "unknown parameter",
        ),
        (
            "command = \"headless\"\nshards = 2\n[grid]\nseed = [1]\n",
            "1 for headless",
        ),
        (
            "command = \"simulate sim1\"\n[grid]\nseed = [1, 2\n",
            "in the sweep file",
        ),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let file = tmp.path().join(format!("bad{i}.toml"));
        std::fs::write(&file, text).unwrap();
        let dir = tmp.path().join(format!("out{i}"));
        let out = run(&["sweep", "plan", s(&file), "--out", s(&dir)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{text}: {err}");
        assert!(
            err.contains(expected),
            "{text}: expected '{expected}' in: {err}"
        );
        assert!(
            !dir.exists(),
            "{text}: a failed plan wrote {}",
            dir.display()
        );
    }
    // A plan never writes over another.
    let dir = tmp.path().join("taken");
    plan(&dir);
    let before = std::fs::read_to_string(dir.join("plan.json")).unwrap();
    let out = run(&["sweep", "plan", s(&sweep_file()), "--out", s(&dir)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not empty"));
    assert_eq!(
        std::fs::read_to_string(dir.join("plan.json")).unwrap(),
        before
    );
}

/// A headless pilot sweep (sweeps/headless_pilot.toml): each cell runs its simulated
/// participants' sessions, then `analyze`; the table has each condition's mean per measure.
#[test]
fn a_headless_pilot_sweep_tabulates_each_condition() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("pilot");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/headless_pilot.toml");
    ok(&["sweep", "plan", s(&file), "--out", s(&dir)]);
    ok(&["sweep", "run", s(&dir), "--missing"]);
    ok(&["sweep", "collect", s(&dir)]);
    let table = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let rows: Vec<Vec<&str>> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    // Every point has both conditions' lane progress on the highway, over 4 participants.
    for point in 0..4 {
        for condition in ["stackelberg", "unified"] {
            let row = rows
                .iter()
                .find(|r| {
                    r[0] == point.to_string()
                        && r[3] == "highway"
                        && r[4] == condition
                        && r[5] == "lane_progress"
                })
                .unwrap_or_else(|| panic!("point {point} {condition}: {table}"));
            assert_eq!(row[6], "4", "participants");
            assert!(row[7].parse::<f64>().unwrap() > 50.0, "{row:?}");
        }
    }
    // The simulated humans drive differently (the role-switching driver makes more progress).
    let highway = |human: &str| -> f64 {
        rows.iter()
            .find(|r| r[1].contains(human) && r[3] == "highway" && r[5] == "lane_progress")
            .unwrap()[7]
            .parse()
            .unwrap()
    };
    assert!(highway("role_switching") > highway("lane_keeper") + 20.0);
}

/// A cell another process is running (it holds the cell's lock) is neither run twice nor
/// collected: `run --cell` refuses it, `--missing` skips it, `collect` lists it as running.
#[test]
fn a_running_cell_is_not_run_twice() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("pilot");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/headless_pilot.toml");
    ok(&["sweep", "plan", s(&file), "--out", s(&dir)]);
    let lock = std::fs::File::create(dir.join("cells/0001/lock")).unwrap();
    lock.try_lock().unwrap();

    let out = run(&["sweep", "run", s(&dir), "--cell", "1"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("running in another process"), "{err}");
    let out = run(&["sweep", "run", s(&dir), "--missing"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("skipping cell(s) [1]"), "{err}");
    assert!(!dir.join("cells/0001/status.json").exists());
    let out = run(&["sweep", "collect", s(&dir)]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("1 of 4 cells") && err.contains("cell 1: still running"),
        "{err}"
    );

    drop(lock);
    ok(&["sweep", "run", s(&dir), "--missing"]);
    ok(&["sweep", "collect", s(&dir)]);
}

/// Every shipped sweep file plans (its cells pass the subcommands' checks), from any folder.
#[test]
fn every_shipped_sweep_plans() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps");
    let tmp = tempfile::tempdir().unwrap();
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let out = tmp.path().join(path.file_stem().unwrap());
            let o = bin()
                .current_dir(tmp.path())
                .args(["sweep", "plan", s(&path), "--out", s(&out)])
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "{}: {}",
                path.display(),
                String::from_utf8_lossy(&o.stderr)
            );
            n += 1;
        }
    }
    assert!(n >= 2, "only {n} sweep files in sweeps/");
}
