//! `influence-sim simulate`: the paper's simulations, headless.

use crate::humans::HumanSpec;
use crate::humans::population::Population;
use crate::sim::output::{self, Summary};
use crate::sim::{Shard, sim1, sim2};
use crate::toys::ToyKind;
use crate::toys::methods::{self, ToyPlannerConfig};
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Simulation {
    /// Unified vs Stackelberg against the role-switching driver on the highway.
    Sim1,
    /// Unified vs Latent in Circle, Driving and Robot.
    Sim2,
    /// Merge the outputs of `--shard` runs.
    Merge,
}

#[derive(Args, Debug, Clone)]
pub struct SimulateArgs {
    #[arg(value_enum)]
    pub which: Simulation,
    /// Number of simulated humans (default: 10 for sim1, 50 for sim2).
    #[arg(long)]
    pub humans: Option<usize>,
    /// Interactions per human.
    #[arg(long, default_value_t = 100)]
    pub interactions: usize,
    /// Output folder.
    #[arg(long, default_value = "sim_out")]
    pub out: PathBuf,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run only shard i of n (e.g. 3/10), for cluster job arrays; merge with `simulate merge`.
    #[arg(long)]
    pub shard: Option<String>,
    /// Simulated human spec (TOML) instead of the default (see humans/ and docs/humans.md).
    #[arg(long)]
    pub human: Option<PathBuf>,
    /// Draw every human from a population (TOML: a spec whose values may be distributions;
    /// humans/population_sim1.toml, humans/population_sim2.toml) instead of one spec; the drawn
    /// parameters go to humans.csv.
    #[arg(long, conflicts_with = "human")]
    pub population: Option<PathBuf>,
    /// For `merge`: the shard output folders.
    #[arg(long, num_args = 1..)]
    pub inputs: Vec<PathBuf>,
    /// sim2: the environments to run (default: all three).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub envs: Vec<ToyKind>,
    /// sim2: the methods to run (default: unified,latent,unified_known_gl). The second is the
    /// baseline that each other is tested against; unified_known_gl is the paper's setting, in
    /// which the robot knows the human's long-term dynamics g_l.
    #[arg(long, value_delimiter = ',')]
    pub methods: Vec<String>,
    /// POMCPOW tree queries per decision: sim1, Unified's interaction-level search (the same as
    /// --param queries=N); sim2, per interaction.
    #[arg(long)]
    pub queries: Option<usize>,
    /// sim2: Unified's particles.
    #[arg(long)]
    pub particles: Option<usize>,
    /// sim2: interactions of look-ahead where the leaf is a rollout (Circle, Robot; Driving
    /// too with `--leaf rollout`).
    #[arg(long)]
    pub depth: Option<usize>,
    /// sim2: depth of the tree where the leaf is a value table (Driving).
    #[arg(long)]
    pub value_depth: Option<usize>,
    /// sim2: what a new leaf of the search is worth (value: Driving's fully observable value
    /// per hypothesis, rollouts elsewhere; rollout: myopic rollouts everywhere).
    #[arg(long, value_enum)]
    pub leaf: Option<methods::ToyLeaf>,
    /// A planner parameter, KEY=VALUE (repeatable): sim1, Unified's (as in a protocol's
    /// `[planner.params]`: temper, queries, depth, particles, ...); sim2, the settings Unified
    /// and Latent share (queries, depth, particles, discount, ucb, ...). Written to run.json.
    #[arg(long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
    /// Run the humans one after the other instead of in parallel (same results, for checks).
    #[arg(long)]
    pub serial: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// The default simulation-1 human (humans/role_switching.toml).
pub const DEFAULT_SIM1_SPEC: &str = include_str!("../../humans/role_switching.toml");

/// The default simulation-2 human, built in so that `simulate sim2` works from any folder.
pub const DEFAULT_SIM2_SPEC: &str = include_str!("../../humans/rule_based.toml");

fn load_spec(path: Option<&Path>, default: &str) -> Result<(HumanSpec, String)> {
    let text = match path {
        Some(p) => crate::study::protocol::read_text(p).map_err(|(e, fix)| {
            let fix = if fix.is_empty() {
                "check the path; the shipped specs are in humans/".into()
            } else {
                fix
            };
            anyhow::anyhow!(
                "cannot read the human spec {}: {e}\n  fix: {fix}",
                p.display()
            )
        })?,
        None => default.to_string(),
    };
    let spec = HumanSpec::parse(&text).with_context(|| match path {
        Some(p)
            if ["{ uniform", "{ int", "{ choice"]
                .iter()
                .any(|d| text.contains(d)) =>
        {
            format!(
                "in the human spec {} (it draws values from distributions: pass a population with \
             --population, not --human)",
                p.display()
            )
        }
        Some(p) => format!("in the human spec {}", p.display()),
        None => "in the built-in human spec".to_string(),
    })?;
    Ok((spec, text))
}

/// The simulations' progress as a terminal bar.
struct Bar(indicatif::ProgressBar);

impl crate::sim::Progress for Bar {
    fn start(&self, jobs: usize) {
        self.0.set_length(jobs as u64);
    }
    fn job_done(&self) {
        self.0.inc(1);
    }
}

fn progress_bar(quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let pb =
        indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} human runs, eta {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    pb
}

/// The sim2 configuration from the command line (also used by tests).
pub fn sim2_config(args: &SimulateArgs) -> Result<(sim2::Sim2Config, ToyPlannerConfig)> {
    let (spec, spec_text) = load_spec(args.human.as_deref(), DEFAULT_SIM2_SPEC)?;
    let mut planner = ToyPlannerConfig::default();
    if let Some(q) = args.queries {
        planner.queries = q;
    }
    if let Some(p) = args.particles {
        planner.particles = p;
    }
    if let Some(d) = args.depth {
        planner.depth = d;
    }
    if let Some(d) = args.value_depth {
        planner.value_depth = d;
    }
    if let Some(leaf) = args.leaf {
        planner.leaf = leaf;
    }
    planner = with_params(planner, &args.params)?;
    if planner.queries == 0
        || planner.particles == 0
        || planner.depth == 0
        || planner.value_depth == 0
    {
        bail!("--queries, --particles, --depth and --value-depth must be at least 1");
    }
    let (humans, shard) = humans_and_shard(args, 50)?;
    let environments = if args.envs.is_empty() {
        ToyKind::ALL.to_vec()
    } else {
        args.envs.clone()
    };
    let (population, spec_text) = population_or(args, spec_text)?;
    let cfg = sim2::Sim2Config {
        environments,
        methods: sim2_methods(&args.methods)?,
        humans,
        interactions: args.interactions,
        seed: args.seed,
        shard,
        spec,
        spec_text,
        settings: serde_json::to_value(&planner)?,
        serial: args.serial,
        population,
    };
    // A population of the wrong kind is an error now, not after the first human.
    crate::humans::toy_params(&cfg.spec_of(0)?, ToyKind::Circle)?;
    Ok((cfg, planner))
}

/// `--param KEY=VALUE` pairs, with each value read as TOML would (integer, float, boolean),
/// else as a string.
fn parse_params(pairs: &[String]) -> Result<toml::Table> {
    let mut table = toml::Table::new();
    for pair in pairs {
        let Some((key, value)) = pair.split_once('=') else {
            bail!("--param {pair}: expected KEY=VALUE, e.g. --param temper=0.1");
        };
        let key = key.trim();
        if key.is_empty() || table.contains_key(key) {
            bail!("--param {pair}: the key is empty or given twice");
        }
        let value = value.trim();
        let parsed = value
            .parse::<i64>()
            .map(toml::Value::Integer)
            .or_else(|_| value.parse::<f64>().map(toml::Value::Float))
            .or_else(|_| value.parse::<bool>().map(toml::Value::Boolean))
            .unwrap_or_else(|_| toml::Value::String(value.to_string()));
        table.insert(key.to_string(), parsed);
    }
    Ok(table)
}

/// Simulation 2's planner settings with `--param` overrides (an unknown key is an error).
fn with_params(planner: ToyPlannerConfig, pairs: &[String]) -> Result<ToyPlannerConfig> {
    let params = parse_params(pairs)?;
    if params.is_empty() {
        return Ok(planner);
    }
    let mut value = serde_json::to_value(&planner)?;
    for (k, v) in params {
        value[k.as_str()] = serde_json::to_value(v)?;
    }
    serde_json::from_value(value).map_err(|e| anyhow::anyhow!("--param: {e}"))
}

/// `--population` loaded, with its text in place of the spec's (run.json keeps it, and merge
/// refuses shards of other populations).
fn population_or(args: &SimulateArgs, spec_text: String) -> Result<(Option<Population>, String)> {
    match &args.population {
        Some(path) => {
            let p = Population::load(path)?;
            let text = p.text.clone();
            Ok((Some(p), text))
        }
        None => Ok((None, spec_text)),
    }
}

/// humans.csv: every drawn human's parameters (all humans, in every shard), one row each.
fn write_humans(
    out: &Path,
    population: Option<&Population>,
    seed: u64,
    humans: usize,
) -> Result<()> {
    let Some(p) = population else {
        return Ok(());
    };
    std::fs::create_dir_all(out)?;
    let path = out.join(output::HUMANS_CSV);
    let mut w = csv::Writer::from_path(&path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    let mut header = vec!["human".to_string()];
    header.extend(p.columns.iter().cloned());
    w.write_record(&header)?;
    for h in 0..humans {
        let mut row = vec![h.to_string()];
        row.extend(p.draw(seed, h)?.values);
        w.write_record(&row)?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))
}

/// `--methods` checked against simulation 2's (all of them when empty).
fn sim2_methods(asked: &[String]) -> Result<Vec<String>> {
    if asked.is_empty() {
        return Ok(methods::METHODS.iter().map(|m| m.to_string()).collect());
    }
    for (i, m) in asked.iter().enumerate() {
        if !methods::METHODS.contains(&m.as_str()) {
            bail!(
                "unknown simulation-2 method '{m}' in --methods\n  fix: choose from {}",
                methods::METHODS.join(", ")
            );
        }
        if asked[..i].contains(m) {
            bail!("--methods lists '{m}' twice");
        }
    }
    Ok(asked.to_vec())
}

/// `--humans` (default `default_humans`) and `--shard`, checked, with `--interactions`.
fn humans_and_shard(args: &SimulateArgs, default_humans: usize) -> Result<(usize, Shard)> {
    if args.interactions == 0 {
        bail!("--interactions must be at least 1");
    }
    let humans = args.humans.unwrap_or(default_humans);
    if humans == 0 {
        bail!("--humans must be at least 1");
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::WHOLE,
    };
    Ok((humans, shard))
}

/// The sim1 configuration from the command line (also used by tests).
pub fn sim1_config(args: &SimulateArgs) -> Result<sim1::Sim1Config> {
    let (spec, spec_text) = load_spec(args.human.as_deref(), DEFAULT_SIM1_SPEC)?;
    let HumanSpec::RoleSwitching(spec) = spec else {
        bail!(
            "simulation 1 needs a role_switching human spec (e.g. humans/role_switching.toml); \
             got a {} spec, which is for simulation 2",
            spec.kind()
        );
    };
    if !args.methods.is_empty() {
        bail!("--methods is for simulation 2; simulation 1 always runs unified and stackelberg");
    }
    // Simulation 2's flags are refused, not ignored: a run must be what its command says.
    for (given, flag) in [
        (args.particles.is_some(), "--particles"),
        (args.depth.is_some(), "--depth"),
        (args.value_depth.is_some(), "--value-depth"),
        (args.leaf.is_some(), "--leaf"),
        (!args.envs.is_empty(), "--envs"),
    ] {
        if given {
            return Err(super::UsageError(format!(
                "{flag} is for simulation 2; simulation 1 takes Unified's settings as --param \
                 KEY=VALUE (e.g. --param depth=6, --param particles=500; docs/unified.md)"
            ))
            .into());
        }
    }
    let mut unified_params = parse_params(&args.params)?;
    // --queries is Unified's tree queries per interaction-level decision, as --param queries.
    if let Some(q) = args.queries {
        if unified_params.contains_key("queries") {
            return Err(super::UsageError(
                "--queries and --param queries=... both given: give one".into(),
            )
            .into());
        }
        unified_params.insert("queries".into(), toml::Value::Integer(q as i64));
    }
    let (humans, shard) = humans_and_shard(args, 10)?;
    let (population, spec_text) = population_or(args, spec_text)?;
    let settings = sim1::Sim1Settings {
        unified_params,
        ..Default::default()
    };
    // An unknown or out-of-range parameter is an error now, not after the first human.
    let check = crate::planners::params::Params::new("unified", &settings.unified_params);
    crate::planners::unified::UnifiedConfig::from_params(&check)?;
    check.finish()?;
    let cfg = sim1::Sim1Config {
        methods: sim1::METHODS.iter().map(|m| m.to_string()).collect(),
        humans,
        interactions: args.interactions,
        seed: args.seed,
        shard,
        spec,
        spec_text,
        settings,
        serial: args.serial,
        population,
    };
    cfg.spec_of(0)?;
    Ok(cfg)
}

fn run_sim1(args: &SimulateArgs) -> Result<()> {
    let cfg = sim1_config(args)?;
    let pb = progress_bar(args.quiet);
    let (rows, meta) = sim1::run(&cfg, &Bar(pb.clone()))?;
    pb.finish_and_clear();
    let summary = output::write_run(&args.out, &rows, &meta)?;
    write_humans(&args.out, cfg.population.as_ref(), cfg.seed, cfg.humans)?;
    if cfg.population.is_some() && summary.is_some() {
        output::write_population_plots(&args.out, &rows, &meta)?;
    }
    report(&args.out, summary.as_ref(), meta.elapsed_s, meta.shard);
    Ok(())
}

fn run_sim2(args: &SimulateArgs) -> Result<()> {
    let (cfg, planner) = sim2_config(args)?;
    let pb = progress_bar(args.quiet);
    let factory = |kind: ToyKind, method: &str, spec: &HumanSpec, seed: u64| {
        let true_gl = crate::humans::toy_params(spec, kind)?.adaptation;
        methods::build(kind, method, &planner, &true_gl, seed)
    };
    let (rows, meta) = sim2::run(&cfg, &factory, &Bar(pb.clone()))?;
    pb.finish_and_clear();
    let summary = output::write_run(&args.out, &rows, &meta)?;
    write_humans(&args.out, cfg.population.as_ref(), cfg.seed, cfg.humans)?;
    if cfg.population.is_some() && summary.is_some() {
        output::write_population_plots(&args.out, &rows, &meta)?;
    }
    report(&args.out, summary.as_ref(), meta.elapsed_s, meta.shard);
    Ok(())
}

fn fmt_opt(x: Option<f64>, digits: usize) -> String {
    match x {
        Some(v) if v.abs() >= 1e6 => format!("{v:.1e}"),
        Some(v) => format!("{v:.digits$}"),
        None => "-".into(),
    }
}

fn fmt_p(p: Option<f64>) -> String {
    match p {
        Some(p) if p < 0.001 => "< .001".into(),
        Some(p) => format!("{p:.3}"),
        None => "-".into(),
    }
}

/// The headline table printed at the end of a run (the README shows it): per environment and
/// measure, each method against the baseline with the paired t-test over humans. With more than
/// one method tested against the baseline, a column says which.
pub fn headline(summary: &Summary) -> String {
    let tests = || summary.environments.values().flat_map(|e| &e.tests);
    let Some(first) = tests().next() else {
        return String::new();
    };
    let several = tests().any(|t| t.a != first.a);
    let (a_head, b_head) = if several {
        ("method | mean ± s.e.".to_string(), &first.b)
    } else {
        (format!("{} (mean ± s.e.)", first.a), &first.b)
    };
    let mut out = format!(
        "| environment | measure | {a_head} | {b_head} (mean ± s.e.) | paired t | df | p |\n|---|---|{}---|---|---|---|---|\n",
        if several { "---|" } else { "" }
    );
    for (env, e) in &summary.environments {
        for t in &e.tests {
            let cell = |m: &str| match e.methods.get(m).and_then(|x| x.get(&t.measure)) {
                Some(v) => format!("{:.3} ± {:.3}", v.mean, v.se),
                None => "-".into(),
            };
            let method = if several {
                format!("{} | ", t.a)
            } else {
                String::new()
            };
            out.push_str(&format!(
                "| {env} | {} | {method}{} | {} | {} | {} | {} |\n",
                t.measure,
                cell(&t.a),
                cell(&t.b),
                fmt_opt(t.t, 2),
                t.df,
                fmt_p(t.p)
            ));
        }
    }
    out
}

fn report(out: &Path, summary: Option<&Summary>, elapsed: f64, shard: Shard) {
    if let Some(s) = summary {
        println!("{}", headline(s));
    } else {
        println!(
            "shard {}/{} written to {}; combine the shards with `influence-sim simulate merge \
             --inputs DIR... --out DIR`",
            shard.index,
            shard.count,
            out.display()
        );
    }
    println!("elapsed_s = {elapsed:.1} (written to {})", out.display());
}

pub fn run(args: &SimulateArgs) -> Result<()> {
    match args.which {
        Simulation::Sim2 => run_sim2(args),
        Simulation::Merge => {
            let (summary, meta) = output::merge(&args.inputs, &args.out)?;
            report(&args.out, Some(&summary), meta.elapsed_s, meta.shard);
            Ok(())
        }
        Simulation::Sim1 => run_sim1(args),
    }
}
