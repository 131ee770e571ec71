//! The byte form of a task, for sending it to another process (Python's `pickle`, a Ray or
//! `multiprocessing` worker), [`encode`]d: a versioned JSON document of the model's arrays (`mdp`'s
//! serde form, exact: floats round-trip), the formula, S_I, the demonstrations and the
//! learning settings. Read back, the task is assembled again by
//! [`mdp::LoadedTask::from_parts`], with every check of a task built in memory, and gives
//! the same results bit for bit (the solvers see the same arrays, in the same order).
//!
//! What is not kept: the task file's path and directory (messages name the task by its
//! `name` instead) and a DFA budget other than the default.

use crate::{IrlError, LearningSettings, LoadedTask};
use mdp::{Mdp, StateId, Trajectory};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The version of the byte forms this build writes and reads; bumped on any change of
/// them.
pub const BYTES_VERSION: u32 = 1;

/// Enough of a byte form to tell its format and version.
#[derive(Deserialize)]
struct Header {
    format: String,
    version: u32,
}

/// A byte form: its format, version and value.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Envelope<T> {
    format: String,
    version: u32,
    value: T,
}

/// The byte form of `value` as `format` (`ltl-irl-task`, `ltl-irl-mdp`, …): a JSON
/// document `{"format", "version", "value"}` whose floats read back exactly.
pub fn encode<T: Serialize>(format: &str, value: &T) -> Vec<u8> {
    let e = Envelope { format: format.to_string(), version: BYTES_VERSION, value };
    // Serialising plain data into memory cannot fail.
    serde_json::to_vec(&e).expect("plain data serialises")
}

/// The value of a byte form written by [`encode`] as `format`; [`IrlError::Bytes`] for
/// one of another format or version, or bytes that do not parse.
pub fn decode<T: DeserializeOwned>(format: &str, bytes: &[u8]) -> Result<T, IrlError> {
    let unreadable =
        |e: serde_json::Error| IrlError::Bytes(format!("not the byte form of {format} ({e})"));
    let header: Header = serde_json::from_slice(bytes).map_err(unreadable)?;
    if header.format != format || header.version != BYTES_VERSION {
        return Err(IrlError::Bytes(format!(
            "a byte form of format `{}` version {}; this ltl_irl {} reads `{format}` version \
             {BYTES_VERSION}: read it with the ltl_irl that wrote it, or build the object again \
             from its files",
            header.format,
            header.version,
            env!("CARGO_PKG_VERSION")
        )));
    }
    let e: Envelope<T> = serde_json::from_slice(bytes).map_err(unreadable)?;
    Ok(e.value)
}

/// The format of a task's byte form.
pub const TASK_FORMAT: &str = "ltl-irl-task";

/// The format of an MDP's byte form.
pub const MDP_FORMAT: &str = "ltl-irl-mdp";

/// A task's parts.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskParts {
    name: String,
    mdp: Mdp,
    /// A grid task's map (the shortest-path expert walks it).
    grid: Option<mdp::Grid>,
    formula: String,
    semantics: ltl::Semantics,
    initial: Vec<StateId>,
    demonstrations: Vec<Trajectory>,
    settings: LearningSettings,
}

/// The byte form of `task`.
pub fn task_to_bytes(task: &LoadedTask) -> Vec<u8> {
    let parts = TaskParts {
        name: task.task.name.clone(),
        mdp: task.mdp.clone(),
        grid: task.grid.clone(),
        formula: task.formula.clone(),
        semantics: task.semantics(),
        initial: task.initial.clone(),
        demonstrations: task.demonstrations.clone(),
        settings: task.settings.clone(),
    };
    encode(TASK_FORMAT, &parts)
}

/// The task of a byte form written by [`task_to_bytes`] ([`decode`]'s errors, and those
/// of [`mdp::LoadedTask::from_parts`] for parts that do not make a task).
pub fn task_from_bytes(bytes: &[u8]) -> Result<LoadedTask, IrlError> {
    let b: TaskParts = decode(TASK_FORMAT, bytes)?;
    if let Some(g) = &b.grid {
        if g.n_rows() * g.n_cols() != b.mdp.n_states() || g.cells().len() != b.mdp.n_states() {
            return Err(IrlError::Bytes(format!(
                "a task's byte form whose {}×{} grid does not fit its MDP of {} states",
                g.n_rows(),
                g.n_cols(),
                b.mdp.n_states()
            )));
        }
    }
    let mut task = LoadedTask::from_parts(
        &b.name,
        b.mdp,
        &b.formula,
        b.semantics,
        Some(b.initial),
        b.demonstrations,
        b.settings,
    )?;
    task.grid = b.grid;
    Ok(task)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Case, FitOptions, Learner};

    fn paper() -> LoadedTask {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/paper/task.ron");
        crate::Task::load(&path).expect("the paper's task")
    }

    /// The task read back fits to the same θ, J and ȳ, bit for bit.
    #[test]
    fn a_task_read_back_learns_the_same_numbers() {
        let task = paper();
        let back = task_from_bytes(&task_to_bytes(&task)).unwrap();
        assert_eq!(back.mdp, task.mdp);
        assert_eq!(back.grid, task.grid);
        assert_eq!(back.demonstrations, task.demonstrations);
        assert_eq!(back.settings, task.settings);
        let fit = |t: &LoadedTask| {
            let learner = Learner::new(t, Case::Three, None, None, None).unwrap();
            let mut opts = FitOptions::new(t.settings.clone());
            opts.settings.max_iters = 20;
            learner.fit(&opts, &mut |_| {}).unwrap()
        };
        let (a, b) = (fit(&task), fit(&back));
        assert_eq!(a.theta, b.theta);
        assert_eq!(a.j.to_bits(), b.j.to_bits());
        assert_eq!(a.satisfaction.per_initial, b.satisfaction.per_initial);
    }

    /// Another version, another format, or bytes that are not a task: a clear error.
    #[test]
    fn other_versions_and_other_bytes_are_refused() {
        let text = String::from_utf8(task_to_bytes(&paper())).unwrap();
        let v2 = text.replacen("\"version\":1", "\"version\":2", 1);
        let mdp = String::from_utf8(encode(MDP_FORMAT, &paper().mdp)).unwrap();
        let cases = [
            (v2.as_str(), "version 2; this ltl_irl"),
            (mdp.as_str(), "format `ltl-irl-mdp` version 1; this ltl_irl"),
            ("{\"format\":\"x\",\"version\":1}", "format `x` version 1"),
            ("not json", "not the byte form of ltl-irl-task"),
        ];
        for (bytes, want) in cases {
            let err = task_from_bytes(bytes.as_bytes()).unwrap_err();
            assert!(err.to_string().contains(want), "{err}");
            assert_eq!(err.kind(), mdp::ErrorKind::BadInput);
        }
    }
}
