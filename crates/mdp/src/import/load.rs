//! The one dispatch from a model file to its reader: a RON MDP ([`crate::general`]), a
//! Storm DRN file ([`super::drn`]), PRISM explicit files ([`super::prism`]) or an ASCII
//! grid map ([`crate::grid`]). A task file names the format ([`crate::ModelSpec`], whose
//! files [`ModelFile::of_spec`] resolves); a path alone (`ltl_irl.Mdp.load`) is read by its
//! extension ([`ModelFile::by_extension`]). Either way [`load`] reads it, through
//! [`crate::input::read_text`] like every input file.

use super::{ImportOptions, ImportedModel, TerminalFn};
use crate::{Grid, Mdp, MdpError, ModelSpec};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A model's files and their format.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ModelFile {
    /// A RON MDP (`.ron`).
    Ron(PathBuf),
    /// A Storm DRN file (`.drn`).
    Drn(PathBuf),
    /// PRISM explicit files: transitions (`.tra`), labels (`.lab`), states (`.sta`,
    /// optional).
    PrismExplicit {
        /// The transitions.
        tra: PathBuf,
        /// The labels.
        lab: PathBuf,
        /// The state valuations, for names.
        sta: Option<PathBuf>,
    },
    /// An ASCII grid map (any other file).
    GridMap(PathBuf),
}

impl ModelFile {
    /// The format of `path` by its extension (case-insensitive): `.ron`, `.drn`, `.tra`
    /// (with the `.lab` of the same stem beside it, and the `.sta` when it exists), and a
    /// grid map for any other.
    pub fn by_extension(path: &Path) -> ModelFile {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        match ext.as_str() {
            "ron" => ModelFile::Ron(path.to_path_buf()),
            "drn" => ModelFile::Drn(path.to_path_buf()),
            "tra" => {
                let sta = path.with_extension("sta");
                ModelFile::PrismExplicit {
                    tra: path.to_path_buf(),
                    lab: path.with_extension("lab"),
                    sta: sta.exists().then_some(sta),
                }
            }
            _ => ModelFile::GridMap(path.to_path_buf()),
        }
    }

    /// The files of a task's model, relative to the task's folder `dir`; `None` for a grid
    /// given inline (`rows`) or without a map.
    pub fn of_spec(spec: &ModelSpec, dir: &Path) -> Option<ModelFile> {
        Some(match spec {
            ModelSpec::Grid { map, .. } => ModelFile::GridMap(dir.join(map.as_ref()?)),
            ModelSpec::Mdp { file } => ModelFile::Ron(dir.join(file)),
            ModelSpec::Drn { file } => ModelFile::Drn(dir.join(file)),
            ModelSpec::PrismExplicit { tra, lab, sta } => ModelFile::PrismExplicit {
                tra: dir.join(tra),
                lab: dir.join(lab),
                sta: sta.as_ref().map(|s| dir.join(s)),
            },
        })
    }

    /// Whether the model comes from a model checker (DRN, PRISM), whose terminal states a
    /// formula picks ([`LoadOptions::terminal`]).
    pub fn is_imported(&self) -> bool {
        matches!(self, ModelFile::Drn(_) | ModelFile::PrismExplicit { .. })
    }
}

/// What a model's format needs beyond its files; each field applies to some formats.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions<'a> {
    /// Grid maps: character → labels (required).
    pub legend: Option<BTreeMap<char, Vec<String>>>,
    /// Grid maps: the labels that make a cell terminal.
    pub terminal_labels: Vec<String>,
    /// Grid maps: the slip probability ([`crate::grid::check_slip`]).
    pub slip: f64,
    /// DRN and PRISM: the propositional formula over the labels that makes a state
    /// terminal (a task's `terminal` field).
    pub terminal: Option<&'a str>,
    /// DRN and PRISM: keep `init` as a proposition.
    pub keep_init: bool,
    /// Where `terminal` is written, for its messages: a task file and its text (`None`:
    /// the model file, no text).
    pub terminal_in: Option<(&'a Path, &'a str)>,
}

/// Reads the model of `file` with `opts` and checks it (every row a distribution, every
/// file named with its line in messages).
pub fn load(file: &ModelFile, opts: &LoadOptions<'_>) -> Result<Mdp, MdpError> {
    let imported = match file {
        ModelFile::Ron(path) => return crate::general::load_mdp_file(path),
        ModelFile::GridMap(path) => return load_grid_map(path, opts),
        ModelFile::Drn(path) => super::drn::load_drn(path)?,
        ModelFile::PrismExplicit { tra, lab, sta } => {
            super::prism::load_prism(tra, lab, sta.as_deref())?
        }
    };
    let model_path = match file {
        ModelFile::Drn(p) | ModelFile::PrismExplicit { tra: p, .. } => p.as_path(),
        _ => unreachable!("the other formats returned above"),
    };
    let (path, text) = opts.terminal_in.unwrap_or((model_path, ""));
    imported_to_mdp(&imported, opts.terminal, opts.keep_init, path, text)
}

/// A grid map file with the options' legend, terminal labels and slip.
fn load_grid_map(path: &Path, opts: &LoadOptions<'_>) -> Result<Mdp, MdpError> {
    let Some(legend) = &opts.legend else {
        return Err(MdpError::Model(
            "a grid map needs `legend` (character → labels); a RON MDP ends in .ron, a DRN \
             file in .drn, PRISM explicit files in .tra"
                .into(),
        ));
    };
    crate::grid::check_slip(opts.slip).map_err(MdpError::Model)?;
    let text = crate::input::read_text(path)?;
    Grid::parse(&text, legend.clone(), opts.terminal_labels.clone(), opts.slip)?.to_mdp()
}

/// The MDP of an imported model (Storm DRN, PRISM explicit) with the states where the
/// propositional formula `terminal` holds made terminal, and `init` kept as a proposition
/// when `keep_init`; `path` and `text` (a task file's, or the model's path and no text)
/// name the field `terminal` in messages.
pub fn imported_to_mdp(
    imported: &ImportedModel,
    terminal_formula: Option<&str>,
    keep_init: bool,
    path: &Path,
    text: &str,
) -> Result<Mdp, MdpError> {
    let terminal = match terminal_formula {
        None => None,
        Some(t) => {
            let f = ltl::parse(t).map_err(|e| MdpError::Formula {
                what: format!("{}: field `terminal`", path.display()),
                message: e.render(t),
            })?;
            if f.eval_propositional(&|_| false).is_none() {
                return Err(MdpError::Invalid {
                    path: path.to_path_buf(),
                    line: crate::task::field_line(text, "terminal"),
                    field: "terminal".into(),
                    message: format!("`{t}` is not propositional; use only &, |, ! and labels"),
                });
            }
            Some(f)
        }
    };
    let holds = |labels: &[String]| {
        terminal.as_ref().is_some_and(|f| {
            f.eval_propositional(&|ap| labels.iter().any(|l| l == ap)).unwrap_or(false)
        })
    };
    let opts = ImportOptions {
        keep_init,
        terminal: terminal.is_some().then_some(&holds as &TerminalFn),
        terminal_source: format!("it satisfies `terminal: {:?}`", terminal_formula.unwrap_or("")),
    };
    imported.to_mdp(&opts)
}

#[cfg(test)]
mod tests {
    use super::ModelFile;
    use std::path::{Path, PathBuf};

    #[test]
    fn the_extension_picks_the_format_and_any_other_file_is_a_grid_map() {
        let p = |s: &str| PathBuf::from(s);
        let cases = [
            ("m.ron", ModelFile::Ron(p("m.ron"))),
            ("m.RON", ModelFile::Ron(p("m.RON"))),
            ("m.drn", ModelFile::Drn(p("m.drn"))),
            (
                "no/such/m.tra",
                ModelFile::PrismExplicit {
                    tra: p("no/such/m.tra"),
                    lab: p("no/such/m.lab"),
                    sta: None,
                },
            ),
            ("map.txt", ModelFile::GridMap(p("map.txt"))),
            ("map", ModelFile::GridMap(p("map"))),
        ];
        for (path, want) in cases {
            let got = ModelFile::by_extension(Path::new(path));
            assert_eq!(got, want, "{path}");
            assert_eq!(got.is_imported(), path.ends_with(".drn") || path.ends_with(".tra"));
        }
    }
}
