//! The feature matrix F ∈ ℝ^{rows × k} (paper Sec. 3), stored as compressed rows: one row
//! per enabled state–action pair of the MDP it belongs to, one column per feature.
//!
//! ```text
//!  row r ──row_ptr──▶ entries e0..e1: (feature[e], value[e]), features ascending
//! ```
//!
//! The row pointers are `u32` (at most [`MAX_FEATURE_ENTRIES`] entries): at N = 1000 a product
//! has 18.4 M rows, whose `usize` pointers were 147 MB of one full evaluation's peak.

use crate::SolverError;

/// The most entries (nonzero feature values) a feature matrix holds: its row pointers are
/// `u32`.
pub const MAX_FEATURE_ENTRIES: usize = u32::MAX as usize;

/// A sparse feature matrix F with named columns; r = Fθ is the reward of each row.
#[derive(Clone, Debug, PartialEq)]
pub struct Features {
    names: Vec<String>,
    row_ptr: Vec<u32>,
    feature: Vec<u32>,
    value: Vec<f64>,
}

impl Features {
    /// Builds F from per-row sparse entries `(feature index, value)`; zero values are
    /// dropped and repeated indices in one row are summed.
    pub fn from_rows(
        names: Vec<String>,
        rows: impl IntoIterator<Item = Vec<(usize, f64)>>,
    ) -> Result<Self, SolverError> {
        let k = names.len();
        let mut row_ptr = vec![0];
        let mut feature = Vec::new();
        let mut value = Vec::new();
        for (r, mut entries) in rows.into_iter().enumerate() {
            entries.sort_by_key(|e| e.0);
            let start = feature.len();
            for (j, x) in entries {
                if j >= k {
                    return Err(SolverError::Dimension(format!(
                        "feature index {j} in row {r} is out of range: there are {k} features"
                    )));
                }
                if !x.is_finite() {
                    return Err(SolverError::Dimension(format!(
                        "feature {} of row {r} is {x}: features must be finite",
                        names[j]
                    )));
                }
                if x == 0.0 {
                    continue;
                }
                if feature.len() > start && *feature.last().unwrap_or(&u32::MAX) as usize == j {
                    *value.last_mut().expect("an entry was pushed") += x;
                } else {
                    feature.push(j as u32);
                    value.push(x);
                }
            }
            row_ptr.push(entry_count(feature.len())?);
        }
        // Grown row by row: give back what the doublings left over.
        row_ptr.shrink_to_fit();
        feature.shrink_to_fit();
        value.shrink_to_fit();
        Ok(Self { names, row_ptr, feature, value })
    }

    /// Number of rows (state–action pairs).
    pub fn n_rows(&self) -> usize {
        self.row_ptr.len() - 1
    }

    /// Number of features k.
    pub fn n_features(&self) -> usize {
        self.names.len()
    }

    /// Names of the features, in column order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The nonzero entries of row `r`: feature indices and values.
    pub fn row(&self, r: usize) -> (&[u32], &[f64]) {
        let e = self.row_ptr[r] as usize..self.row_ptr[r + 1] as usize;
        (&self.feature[e.clone()], &self.value[e])
    }

    /// F(r, j).
    pub fn get(&self, r: usize, j: usize) -> f64 {
        let (f, v) = self.row(r);
        f.iter().position(|&x| x as usize == j).map_or(0.0, |i| v[i])
    }

    /// The column `j` as a dense vector over rows.
    pub fn column(&self, j: usize) -> Vec<f64> {
        (0..self.n_rows()).map(|r| self.get(r, j)).collect()
    }

    /// r = Fθ.
    pub fn reward(&self, theta: &[f64]) -> Vec<f64> {
        (0..self.n_rows())
            .map(|r| {
                let (f, v) = self.row(r);
                f.iter().zip(v).map(|(&j, &x)| x * theta[j as usize]).sum()
            })
            .collect()
    }

    /// Fᵀ x for a vector x over rows.
    pub fn transpose_times(&self, x: &[f64]) -> Vec<f64> {
        self.transpose_times_by(|r| x[r])
    }

    /// Fᵀ x for x over rows given row by row by `x(r)`, without a vector of them.
    pub fn transpose_times_by(&self, x: impl Fn(usize) -> f64) -> Vec<f64> {
        let mut out = vec![0.0; self.n_features()];
        for r in 0..self.n_rows() {
            let (f, v) = self.row(r);
            let xr = x(r);
            for (&j, &val) in f.iter().zip(v) {
                out[j as usize] += val * xr;
            }
        }
        out
    }

    /// A copy with rows re-indexed: row `r` of the result is row `map[r]` of `self`.
    /// Lifts features of a base MDP to a product whose rows map back to base rows. An
    /// error where the copy would hold more than [`MAX_FEATURE_ENTRIES`] entries.
    pub fn gather_rows(&self, map: impl IntoIterator<Item = usize>) -> Result<Self, SolverError> {
        let mut row_ptr = vec![0];
        let mut feature = Vec::new();
        let mut value = Vec::new();
        for src in map {
            let (f, v) = self.row(src);
            feature.extend_from_slice(f);
            value.extend_from_slice(v);
            row_ptr.push(entry_count(feature.len())?);
        }
        Ok(Self { names: self.names.clone(), row_ptr, feature, value })
    }
}

/// `entries` as a row pointer, or the error of a matrix over [`MAX_FEATURE_ENTRIES`].
fn entry_count(entries: usize) -> Result<u32, SolverError> {
    u32::try_from(entries).map_err(|_| {
        SolverError::Dimension(format!(
            "the feature matrix has more than {MAX_FEATURE_ENTRIES} nonzero entries: use fewer \
             features per row or a smaller model"
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::{Features, MAX_FEATURE_ENTRIES, entry_count};

    #[test]
    fn row_pointers_past_u32_are_an_error_not_a_wrap() {
        assert_eq!(entry_count(MAX_FEATURE_ENTRIES).ok(), Some(u32::MAX));
        let err = entry_count(MAX_FEATURE_ENTRIES + 1).expect_err("past u32");
        assert!(err.to_string().contains("nonzero entries"), "{err}");
    }

    #[test]
    fn rows_read_back_through_u32_pointers() {
        let names = vec!["a".to_string(), "b".to_string()];
        let f = Features::from_rows(names, [vec![(1, 2.0), (0, 1.0)], vec![], vec![(1, 3.0)]])
            .expect("valid rows");
        assert_eq!(f.row(0), (&[0, 1][..], &[1.0, 2.0][..]));
        assert_eq!(f.row(1), (&[][..], &[][..]));
        let g = f.gather_rows([2, 0]).expect("small");
        assert_eq!((g.n_rows(), g.get(0, 1), g.get(1, 0)), (2, 3.0, 1.0));
    }
}
