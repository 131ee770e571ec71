//! The worlds of the study (issue 31): the paper's grid and two others, each with the
//! counts, experts and procedures it runs, and the streams of demonstrations drawn in it.

use super::{Config, ExpertKind};
use crate::study::Procedure;
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A world of the study: a task the experts draw from and the learners learn on.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum World {
    /// The paper's 10 × 10 grid (fixtures/paper), every section of the report.
    Paper,
    /// gymnasium's FrozenLake 8 × 8, slippery, `!h U g` (fixtures/frozenlake).
    Frozenlake,
    /// A generated 20 × 20 grid with three goals in sequence (fixtures/grid20).
    Grid20,
}

impl World {
    /// The name in rows, ids and tables, and the folder under fixtures/.
    pub fn key(self) -> &'static str {
        match self {
            World::Paper => "paper",
            World::Frozenlake => "frozenlake",
            World::Grid20 => "grid20",
        }
    }

    /// The counts of its sets: the study's, fewer in the 20 × 20 grid (1,478 product
    /// states, three times the paper's); in the quick subset, count 4 alone outside the
    /// paper's world.
    pub fn counts(self, cfg: &Config) -> Vec<usize> {
        match self {
            World::Paper => cfg.counts.clone(),
            _ if cfg.quick => vec![4],
            World::Grid20 => {
                cfg.counts.iter().copied().filter(|n| [1, 4, 16].contains(n)).collect()
            }
            World::Frozenlake => cfg.counts.clone(),
        }
    }

    /// The experts that draw its demonstrations: both, but in the 20 × 20 grid only the
    /// shortest-path expert. The soft expert's reward (±8 on DFA transitions, γ = 0.9)
    /// is discounted to nothing over the tens of steps between goals there: none of
    /// 1,000 draws of 200 steps from cell r11c14 visits the three goals in order.
    pub fn experts(self, cfg: &Config) -> Vec<ExpertKind> {
        match self {
            World::Grid20 => {
                cfg.experts.iter().copied().filter(|&e| e == ExpertKind::ShortestPath).collect()
            }
            _ => cfg.experts.clone(),
        }
    }

    /// The procedures of its runs: both, converged only in the 20 × 20 grid (and, in the
    /// quick subset, outside the paper's world).
    pub fn procedures(self, cfg: &Config) -> Vec<Procedure> {
        match self {
            World::Paper => vec![Procedure::Exact, Procedure::Converged],
            World::Grid20 => vec![Procedure::Converged],
            World::Frozenlake if cfg.quick => vec![Procedure::Converged],
            World::Frozenlake => vec![Procedure::Exact, Procedure::Converged],
        }
    }
}

/// One (world, expert, seed) stream of demonstrations.
#[derive(Clone, Debug)]
pub(crate) struct Stream {
    pub(crate) world: World,
    pub(crate) expert: ExpertKind,
    pub(crate) seed: u64,
    pub(crate) demos: Vec<mdp::Trajectory>,
    /// Trajectories drawn to keep `demos`.
    pub(crate) drawn: usize,
}

impl Stream {
    /// `shortest-path-s1` (the paper's world), `frozenlake-boltzmann-s3`.
    pub(crate) fn id(&self) -> String {
        let world = match self.world {
            World::Paper => String::new(),
            w => format!("{}-", w.key()),
        };
        format!("{world}{}-s{}", self.expert.key(), self.seed)
    }
}

/// The tasks of `cfg`'s worlds but the paper's, from the folders beside `paper_fixtures`
/// (fixtures/paper).
pub(crate) fn load_worlds(
    paper_fixtures: &Path,
    cfg: &Config,
) -> anyhow::Result<Vec<(World, irl::LoadedTask)>> {
    let root = paper_fixtures.parent().unwrap_or(paper_fixtures);
    cfg.worlds
        .iter()
        .filter(|&&w| w != World::Paper)
        .map(|&w| Ok((w, load_world(root, w)?)))
        .collect()
}

/// Loads the task of a world other than the paper's.
fn load_world(root: &Path, world: World) -> anyhow::Result<irl::LoadedTask> {
    let path = root.join(world.key()).join("task.ron");
    irl::Task::load(&path).with_context(|| format!("loading {}", path.display()))
}
