//! What the learners are measured against (issue 31): each expert's own satisfaction
//! over S_I, and behavioural cloning on every demonstration set.
//!
//! * **The experts** on the paper's grid: [`crate::study::experts`] (the planner's
//!   plans, the Boltzmann soft policy), shared with reproduce-paper's Figure 3.
//!   In the other worlds the shortest-path expert is [`irl::ShortestPath`], a stationary
//!   policy for each tie-break preference drawn per demonstration: its satisfaction is the
//!   mean over the |A|! preferences of each policy's ȳ.
//!   The Boltzmann expert is its soft policy in every world.
//! * **Behavioural cloning** on the product: π(a | s̄) = (n(s̄, a) + 1) / (n(s̄) + |A(s̄)|)
//!   from the lifted demonstrations' counts (a Laplace prior; unvisited states uniform),
//!   judged like a learned policy.

use super::*;
use crate::study::experts;
use irl::{Case, FitOptions, Learner};

/// The regions of a world whose cells below 0.5 are counted. The paper's grid: the upper
/// left (rows 1–4 × columns 1–6, next to yellow, where the first version's Boltzmann
/// expert rarely started), the undemonstrated upper right (rows 1–3 × columns 8–10), and
/// the rest; the other worlds: one region.
pub(crate) fn region(world: World, cell: &str) -> &'static str {
    if world != World::Paper {
        return "everywhere";
    }
    match crate::study::rc(cell) {
        Some((r, c)) if r <= 4 && c <= 6 => "upper-left",
        Some((r, c)) if r <= 3 && c >= 8 => "upper-right",
        _ => "elsewhere",
    }
}

/// The names of [`region`]'s regions of `world`.
pub(crate) fn regions(world: World) -> &'static [&'static str] {
    match world {
        World::Paper => &["upper-left", "upper-right", "elsewhere"],
        _ => &["everywhere"],
    }
}

/// Initial cells with ȳ < 0.5, per [`region`] (every region named, 0 included).
pub(crate) fn below_half(world: World, per_initial: &[(String, f64)]) -> BTreeMap<String, usize> {
    let mut out: BTreeMap<String, usize> =
        regions(world).iter().map(|r| (r.to_string(), 0)).collect();
    for (cell, y) in per_initial {
        if *y < 0.5 {
            *out.entry(region(world, cell).to_string()).or_default() += 1;
        }
    }
    out
}

/// A row that is not a learning run: an expert's own satisfaction, or behavioural
/// cloning on one set.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct BaselineRow {
    pub(crate) id: String,
    pub(crate) world: World,
    pub(crate) expert: ExpertKind,
    /// `expert` or `bc`.
    pub(crate) method: String,
    /// The set's seed and count (behavioural cloning; none for an expert).
    pub(crate) seed: Option<u64>,
    pub(crate) count: Option<usize>,
    /// min, mean and argmin of ȳ over the initial cells judged.
    pub(crate) min: f64,
    pub(crate) mean: f64,
    pub(crate) argmin: String,
    /// min over the cells judged of ȳ / P_max (cells with P_max = 0 left out).
    pub(crate) worst_ratio: f64,
    /// How many initial cells were judged, and the cells left out (an expert's cells
    /// without a plan).
    pub(crate) cells: usize,
    pub(crate) left_out: Vec<String>,
    pub(crate) below_half: BTreeMap<String, usize>,
    /// The fraction of the expert's drawn trajectories it kept (they satisfy φ), over
    /// [`ACCEPTANCE_DRAWS`] demonstrations of its own (none for the paper's planner, which
    /// draws no trajectory it rejects).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) acceptance: Option<f64>,
    /// P_max's min and mean over S_I (expert rows), what no policy exceeds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) p_max: Option<(f64, f64)>,
}

/// The Case 2 learner of `task`: its product is the task's, with the demonstrations'
/// counts.
fn case2(task: &irl::LoadedTask) -> anyhow::Result<Learner<'_>> {
    Learner::new_as(task, Case::Two, None, None, None, irl::Terminal::Stop)
        .context("preparing the product")
}

/// P_max at each initial cell of a world's product, by the cell's name.
pub(crate) type PMax = BTreeMap<String, f64>;

/// [`PMax`] of `task` (one interval iteration on its product): what every baseline row of
/// the world divides by.
pub(crate) fn p_max_by_cell(task: &irl::LoadedTask) -> anyhow::Result<BTreeMap<String, f64>> {
    let product = task.product(&task.dfa_budget)?;
    let best = irl::reachability(&product, solvers::reach::Extremum::Max, &Default::default())?;
    Ok(product
        .mdp()
        .initial()
        .map(|i| (task.mdp.state_name(product.origin(i).0.idx()).to_string(), best.value[i]))
        .collect())
}

/// The row of `e`'s own satisfaction in `world`, if the study has one.
pub(crate) fn expert_row(s: &Study, world: World, e: ExpertKind) -> Option<&BaselineRow> {
    s.baselines.iter().find(|b| b.method == "expert" && b.world == world && b.expert == e)
}

/// min over `per` of ȳ / P_max (cells with P_max = 0 left out; 1 when all are).
fn worst_ratio(per: &[(String, f64)], p_max: &BTreeMap<String, f64>) -> f64 {
    per.iter()
        .filter_map(|(c, y)| p_max.get(c).filter(|&&p| p > 0.0).map(|p| y / p))
        .fold(1.0, f64::min)
}

/// Each expert's own satisfaction in each world (`p_max`: each world's [`PMax`]).
pub(crate) fn experts(s: &Study, p_max: &[(World, PMax)]) -> anyhow::Result<Vec<BaselineRow>> {
    let mut out = Vec::new();
    for (world, p_max) in p_max {
        let world = *world;
        let task = s.world_task(world);
        let learner = experts::judge(task)?;
        let opts = FitOptions::new(task.settings.clone());
        let product = learner.learning_product().context("Case 2 has a product")?;
        let n = p_max.len().max(1) as f64;
        let p_max_over = (
            p_max.values().copied().fold(f64::INFINITY, f64::min),
            p_max.values().sum::<f64>() / n,
        );
        for e in world.experts(&s.cfg) {
            let (per, left_out) = match (e, world) {
                (ExpertKind::ShortestPath, World::Paper) => experts::planner(task)?,
                (ExpertKind::ShortestPath, _) => {
                    (mixture_satisfaction(&learner, product, &opts)?, Vec::new())
                }
                (ExpertKind::Boltzmann, _) => (experts::boltzmann(task)?, Vec::new()),
            };
            let acceptance = acceptance(world, e, task)?;
            let (min, mean, argmin) = experts::over(&per);
            out.push(BaselineRow {
                id: format!("{}-{}-expert", world.key(), e.key()),
                world,
                expert: e,
                method: "expert".into(),
                seed: None,
                count: None,
                min,
                mean,
                argmin,
                worst_ratio: worst_ratio(&per, p_max),
                cells: per.len(),
                left_out,
                below_half: below_half(world, &per),
                acceptance,
                p_max: Some(p_max_over),
            });
        }
    }
    Ok(out)
}

/// Demonstrations drawn (seed 0) to measure an expert's acceptance rate, whatever the
/// study's counts, so that the quick subset's rows equal the full study's.
pub(crate) const ACCEPTANCE_DRAWS: usize = 200;

/// kept / drawn of [`ACCEPTANCE_DRAWS`] demonstrations of `e` in `world` (none for the
/// paper's planner).
fn acceptance(world: World, e: ExpertKind, task: &irl::LoadedTask) -> anyhow::Result<Option<f64>> {
    Ok(match (world, e) {
        (World::Paper, ExpertKind::ShortestPath) => None,
        (_, ExpertKind::ShortestPath) => {
            Some(irl::ShortestPath::default().draws(task, ACCEPTANCE_DRAWS, 0)?.acceptance_rate())
        }
        (_, ExpertKind::Boltzmann) => {
            Some(irl::Boltzmann::default().draws(task, ACCEPTANCE_DRAWS, 0)?.acceptance_rate())
        }
    })
}

/// The generic shortest-path expert's ȳ from every initial cell: it draws its tie-break
/// preference uniformly per demonstration, so its ȳ is the mean over the |A|!
/// preferences of the ȳ of each one's stationary policy (`irl::ShortestPath::policy`).
fn mixture_satisfaction(
    learner: &Learner<'_>,
    product: &mdp::Product,
    opts: &FitOptions,
) -> anyhow::Result<Vec<(String, f64)>> {
    let n_actions = product.mdp().n_actions();
    let actions: Vec<mdp::ActionId> = (0..n_actions as u32).map(mdp::ActionId).collect();
    let prefs = mdp::expert::permutations(&actions);
    let expert = irl::ShortestPath::default();
    let mut sum: Vec<(String, f64)> = Vec::new();
    for pref in &prefs {
        let pi = expert.policy(product, pref)?;
        let (_, sat) = learner.satisfaction(&pi, opts)?;
        if sum.is_empty() {
            sum = sat.per_initial.iter().map(|(c, _)| (c.clone(), 0.0)).collect();
        }
        for (acc, (_, y)) in sum.iter_mut().zip(&sat.per_initial) {
            acc.1 += y / prefs.len() as f64;
        }
    }
    Ok(sum)
}

/// Behavioural cloning on `set` (the demonstrations of `task`), judged on the product
/// against its world's `p_max`.
pub(crate) fn cloning(
    set: &DemoSet,
    task: &irl::LoadedTask,
    p_max: &PMax,
) -> anyhow::Result<BaselineRow> {
    let learner = case2(task)?;
    let m = learner.learning_mdp();
    let counts = learner.counts();
    let mut pi = vec![0.0; m.n_rows()];
    for i in 0..m.n_states() {
        let rows = m.rows(i);
        let n: f64 = rows.clone().map(|r| counts[r]).sum();
        let k = rows.len() as f64;
        for r in rows {
            pi[r] = (counts[r] + 1.0) / (n + k);
        }
    }
    let opts = FitOptions::new(task.settings.clone());
    let (_, sat) = learner.satisfaction(&pi, &opts)?;
    Ok(BaselineRow {
        id: format!("{}-bc", set.id()),
        world: set.world,
        expert: set.expert,
        method: "bc".into(),
        seed: Some(set.seed),
        count: Some(set.count),
        min: sat.min,
        mean: sat.mean,
        argmin: sat.argmin,
        worst_ratio: worst_ratio(&sat.per_initial, p_max),
        cells: sat.per_initial.len(),
        left_out: Vec::new(),
        below_half: below_half(set.world, &sat.per_initial),
        acceptance: None,
        p_max: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_and_counts_below_half() {
        assert_eq!(region(World::Paper, "r1c1"), "upper-left");
        assert_eq!(region(World::Paper, "r2c9"), "upper-right");
        assert_eq!(region(World::Paper, "r7c5"), "elsewhere");
        assert_eq!(region(World::Frozenlake, "r1c1"), "everywhere");
        let per = [("r1c1".to_string(), 0.1), ("r1c3".into(), 0.49), ("r9c9".into(), 0.5)];
        let b = below_half(World::Paper, &per);
        assert_eq!((b["upper-left"], b["upper-right"], b["elsewhere"]), (2, 0, 0));
    }
}
