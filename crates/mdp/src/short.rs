//! Numbers in messages, in short form: `1e-300`, not a `0.` and 299 zeros.

use std::fmt;

/// Displays an `f64` in plain decimal where that is short (`0.01`, `600`, `-2.5`) and in
/// scientific notation otherwise (`1e-300`, `1e308`, `-3.2e-7`): below 10⁻⁴ or from 10¹⁵
/// in magnitude. Both are the shortest digits that read back as the same number.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Short(pub f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let a = x.abs();
        if x.is_finite() && x != 0.0 && !(1e-4..1e15).contains(&a) {
            write!(f, "{x:e}")
        } else {
            write!(f, "{x}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Short;

    #[test]
    fn numbers_are_short_and_read_back_as_themselves() {
        let cases = [
            (-1e-300, "-1e-300"),
            (1e308, "1e308"),
            (0.01, "0.01"),
            (600.0, "600"),
            (0.0, "0"),
            (-2.5, "-2.5"),
            (1.0e-4, "0.0001"),
            (3.25e-7, "3.25e-7"),
            (123456789012345.0, "123456789012345"),
            (1e15, "1e15"),
            (f64::INFINITY, "inf"),
            (f64::NAN, "NaN"),
        ];
        for (x, text) in cases {
            let shown = Short(x).to_string();
            assert_eq!(shown, text);
            if x.is_finite() {
                assert_eq!(shown.parse::<f64>().unwrap(), x);
            }
        }
    }
}
