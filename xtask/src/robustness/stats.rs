//! The statistics of the study's verdicts (issue 31): the fraction of seeds that reach a
//! level with a percentile-bootstrap interval, and the two-sided sign test of paired
//! per-seed differences. Deterministic: the bootstrap draws from a fixed seed, so the
//! report regenerates byte for byte.

use rand::{Rng, SeedableRng};

/// Bootstrap resamples of an interval.
pub(crate) const RESAMPLES: usize = 2000;

/// The seed of the bootstrap's ChaCha8 stream.
const BOOTSTRAP_SEED: u64 = 31;

/// A fraction of seeds with its 95% percentile-bootstrap interval.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Fraction {
    /// k / n.
    pub(crate) value: f64,
    /// The 2.5% quantile of the resampled fractions.
    pub(crate) low: f64,
    /// The 97.5% quantile.
    pub(crate) high: f64,
    /// n, the seeds it is over.
    pub(crate) n: usize,
}

impl Fraction {
    /// `62% [41, 80]` (n = 20), or `–` over no seed.
    pub(crate) fn show(&self) -> String {
        if self.n == 0 {
            return "–".into();
        }
        format!("{:.0}% [{:.0}, {:.0}]", 100.0 * self.value, 100.0 * self.low, 100.0 * self.high)
    }
}

/// The fraction of `hits` that are true, with the 95% interval of [`RESAMPLES`] bootstrap
/// resamples (seeds drawn with replacement). Over no seed: NaN with n = 0.
pub(crate) fn fraction(hits: &[bool]) -> Fraction {
    let n = hits.len();
    if n == 0 {
        return Fraction { value: f64::NAN, low: f64::NAN, high: f64::NAN, n };
    }
    let k = hits.iter().filter(|&&h| h).count();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(BOOTSTRAP_SEED);
    let mut resampled: Vec<usize> =
        (0..RESAMPLES).map(|_| (0..n).filter(|_| hits[rng.random_range(0..n)]).count()).collect();
    resampled.sort_unstable();
    let at = |q: f64| resampled[((q * RESAMPLES as f64) as usize).min(RESAMPLES - 1)] as f64;
    Fraction {
        value: k as f64 / n as f64,
        low: at(0.025) / n as f64,
        high: at(0.975) / n as f64,
        n,
    }
}

/// A paired comparison: per-seed differences b − a, counted beyond a tie.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct SignTest {
    /// Seeds where b − a > tie.
    pub(crate) better: usize,
    /// Seeds where b − a < −tie.
    pub(crate) worse: usize,
    /// Seeds within the tie.
    pub(crate) ties: usize,
    /// The median of b − a.
    pub(crate) median: f64,
    /// Two-sided exact binomial p-value of better against worse (ties dropped); 1 when
    /// no pair differs.
    pub(crate) p: f64,
}

/// The sign test of the pairs (a, b), differences within `tie` counted as ties.
pub(crate) fn sign_test(pairs: &[(f64, f64)], tie: f64) -> SignTest {
    let d: Vec<f64> = pairs.iter().map(|(a, b)| b - a).collect();
    let better = d.iter().filter(|&&x| x > tie).count();
    let worse = d.iter().filter(|&&x| x < -tie).count();
    let ties = d.len() - better - worse;
    SignTest { better, worse, ties, median: median(&d), p: binomial_two_sided(better, worse) }
}

/// P(X ≤ min(k, m)) + P(X ≥ max(k, m)) for X ~ Binomial(k + m, ½), at most 1.
fn binomial_two_sided(k: usize, m: usize) -> f64 {
    let n = k + m;
    if n == 0 {
        return 1.0;
    }
    let lo = k.min(m);
    // Σ_{i ≤ lo} C(n, i) / 2^n in logs (n is at most a few hundred seeds).
    let ln_choose = |i: usize| -> f64 {
        (1..=i).map(|j| ((n - i + j) as f64).ln() - (j as f64).ln()).sum::<f64>()
    };
    let tail: f64 = (0..=lo).map(|i| (ln_choose(i) - n as f64 * 2f64.ln()).exp()).sum();
    (2.0 * tail).min(1.0)
}

/// The median of `v` (NaN when empty).
pub(crate) fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    if s.len() % 2 == 1 { s[m] } else { 0.5 * (s[m - 1] + s[m]) }
}

/// ȳ as the report shows it: clamped to [0, 1], and `< 1e-12` below that (solver noise
/// of order 1e-16 is no probability to print).
pub(crate) fn show_y(y: f64) -> String {
    let y = y.clamp(0.0, 1.0);
    if y < 1e-12 { "< 1e-12".into() } else { crate::study::sig(y, 3) }
}

/// A ratio of probabilities (learned ÷ expert): not clamped (a learner may beat its
/// expert), `< 1e-12` below that.
pub(crate) fn show_ratio(r: f64) -> String {
    if !r.is_finite() {
        return "–".into();
    }
    if r < 1e-12 { "< 1e-12".into() } else { crate::study::sig(r, 3) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sign_test_matches_the_binomial_tables() {
        // 9 of 10 better: p = 2 · 11 / 1024.
        let pairs: Vec<(f64, f64)> =
            (0..10).map(|i| if i == 0 { (1.0, 0.0) } else { (0.0, 1.0) }).collect();
        let t = sign_test(&pairs, 1e-3);
        assert_eq!((t.better, t.worse, t.ties), (9, 1, 0));
        assert!((t.p - 22.0 / 1024.0).abs() < 1e-12, "{}", t.p);
        // Balanced: p = 1; all ties: p = 1.
        assert_eq!(sign_test(&[(0.0, 1.0), (1.0, 0.0)], 1e-3).p, 1.0);
        let t = sign_test(&[(0.5, 0.5000001); 4], 1e-3);
        assert_eq!((t.ties, t.p), (4, 1.0));
        // 20 of 20: p = 2 / 2^20.
        let t = sign_test(&[(0.0, 1.0); 20], 1e-3);
        assert!((t.p - 2.0 / (1u64 << 20) as f64).abs() < 1e-15);
    }

    #[test]
    fn bootstrap_intervals_contain_the_fraction_and_are_degenerate_at_the_ends() {
        let all = fraction(&[true; 20]);
        assert_eq!((all.value, all.low, all.high), (1.0, 1.0, 1.0));
        let none = fraction(&[false; 20]);
        assert_eq!((none.value, none.low, none.high), (0.0, 0.0, 0.0));
        let half: Vec<bool> = (0..20).map(|i| i % 2 == 0).collect();
        let f = fraction(&half);
        assert_eq!(f.value, 0.5);
        // The normal approximation: 0.5 ± 1.96 · sqrt(0.25 / 20) ≈ [0.28, 0.72].
        assert!(f.low > 0.2 && f.low < 0.35 && f.high > 0.65 && f.high < 0.8, "{f:?}");
        assert_eq!(fraction(&half), f, "deterministic");
        assert_eq!(f.show(), format!("50% [{:.0}, {:.0}]", 100.0 * f.low, 100.0 * f.high));
        assert_eq!(fraction(&[true, false, false, false]).show().split(' ').next(), Some("25%"));
        assert!(fraction(&[]).value.is_nan());
    }

    #[test]
    fn median_takes_the_middle_or_the_mean_of_the_middle_two() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[7.0]), 7.0);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn y_is_clamped_and_noise_is_not_printed() {
        assert_eq!(show_y(-1.8e-16), "< 1e-12");
        assert_eq!(show_y(2.3e-322), "< 1e-12");
        assert_eq!(show_y(1.0 + 1e-15), "1.00");
        assert_eq!(show_y(0.5), "0.500");
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(
            (show_ratio(1.008), show_ratio(1e-20), show_ratio(f64::NAN)),
            ("1.01".into(), "< 1e-12".into(), "–".into())
        );
    }
}
