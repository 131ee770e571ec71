//! Sparse labelled MDPs for `ltl-irl`: the checked builder, grid worlds, general MDPs read
//! from RON, the product M × A_φ with a DFA, demonstrations and their image h(τ) in the
//! product, task files, Storm DRN and PRISM explicit imports, the random grid task
//! generator and the paper's expert.
//!
//! Architecture invariants: no dense |S|×|A|×|S| array anywhere (memory grows with the
//! number of transitions); this crate does not depend on faer and does no numerics beyond
//! checking that rows are distributions; it reads files (task, map, model, demonstrations)
//! but writes none: writing is for `app` and `xtask`.

mod builder;
pub mod demo;
pub mod drn;
mod error;
pub mod expert;
pub mod general;
pub mod generator;
pub mod grid;
pub mod import;
pub mod input;
pub mod limits;
mod model;
mod names;
pub mod product;
mod ron_hint;
pub mod sequence_grid;
mod short;
pub mod task;
mod wire;

pub use builder::{MdpBuilder, NORMALISE_ABOVE, ROW_SUM_TOL};
pub use demo::{Trajectory, TrajectoryRecord};
pub use error::MdpError;
pub use generator::{GeneratedTask, GridTaskGen};
pub use grid::{GRID_ACTIONS, Grid};
pub use ltl::ErrorKind;
pub use model::{ActionId, Mdp, POLICY_SUM_TOL, StateId};
pub use names::Names;
pub use product::{Product, ProductTrajectory, Terminal};
pub use short::{Fixed, Short};
pub use task::{
    Demonstrations, FieldError, LearningSection, LoadedTask, ModelSpec, Task, TaskFile, Unread,
};
