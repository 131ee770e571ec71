//! Numbers in messages, in short form: `1e-300`, not a `0.` and 299 zeros; and numbers
//! in tables with a fixed number of decimals, `1.5e300` rather than 301 digits.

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

/// Displays an `f64` with a fixed number of decimals, as `{:.N}` does (`0.308235`,
/// `-2.500000`, `+1.000000` with the `+` flag), for the columns of a table; but from 10¹⁵
/// in magnitude in scientific notation with as many decimals in the mantissa
/// (`4.454347e306`), where `{:.N}` would spell out every digit of the integer part.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Fixed(pub f64, pub usize);

impl fmt::Display for Fixed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Fixed(x, digits) = *self;
        let sign = if f.sign_plus() && x.is_sign_positive() && !x.is_nan() { "+" } else { "" };
        if x.is_finite() && x.abs() >= 1e15 {
            write!(f, "{sign}{x:.digits$e}")
        } else {
            write!(f, "{sign}{x:.digits$}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Fixed, Short};

    #[test]
    fn fixed_decimals_unless_the_integer_part_is_long() {
        let cases = [
            (0.308235, 6, "0.308235"),
            (96.4824744, 6, "96.482474"),
            (1e-9, 6, "0.000000"),
            (-2.5, 3, "-2.500"),
            (999999999999999.0, 1, "999999999999999.0"),
            (1e15, 2, "1.00e15"),
            (4.454347296e306, 6, "4.454347e306"),
            (-8.6e151, 6, "-8.600000e151"),
            (f64::INFINITY, 6, "inf"),
        ];
        for (x, digits, text) in cases {
            assert_eq!(Fixed(x, digits).to_string(), text);
        }
        assert_eq!(format!("{:+}", Fixed(20.0219, 6)), "+20.021900");
        assert_eq!(format!("{:+}", Fixed(-1e300, 6)), "-1.000000e300");
        assert_eq!(format!("{:+}", Fixed(1e300, 2)), "+1.00e300");
    }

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
