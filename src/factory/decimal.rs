//! Plain decimals (`-12.5`, `3`, `+0.25`) split into their exact parts, for the fast
//! paths of the two readers of large text files: the OBJ reader's `f32` coordinates
//! ([`super::obj`]) and the sphere lists' `f64` numbers ([`super::spheres`]). Each reader
//! divides the parts when they are exact in its type (Clinger's fast path) and hands
//! anything else to the standard parser.

/// A plain decimal: `mantissa / 10^after`, negated when `negative`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct PlainDecimal {
    pub negative: bool,
    /// The digits read as one integer, the point left out.
    pub mantissa: u64,
    /// How many digits follow the point (0 without one).
    pub after: usize,
}

/// `b` as an optional sign and 1 to 19 digits with at most one point among them (19
/// digits keep the mantissa within a `u64`), or `None` for anything else: exponents,
/// `inf`, `nan`, longer mantissas, stray characters.
#[inline(always)]
pub(super) fn plain_decimal(b: &[u8]) -> Option<PlainDecimal> {
    let (negative, digits) = match b.first() {
        Some(b'-') => (true, &b[1..]),
        Some(b'+') => (false, &b[1..]),
        _ => (false, b),
    };
    let (mut mantissa, mut count, mut point) = (0u64, 0usize, None);
    for (i, &c) in digits.iter().enumerate() {
        match c {
            b'0'..=b'9' if count < 19 => {
                mantissa = mantissa * 10 + u64::from(c - b'0');
                count += 1;
            }
            b'.' if point.is_none() => point = Some(i),
            _ => return None,
        }
    }
    if count == 0 {
        return None;
    }
    Some(PlainDecimal {
        negative,
        mantissa,
        after: point.map_or(0, |p| digits.len() - 1 - p),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_plain_decimals_and_refuses_the_rest() {
        let d = |negative, mantissa, after| {
            Some(PlainDecimal {
                negative,
                mantissa,
                after,
            })
        };
        assert_eq!(plain_decimal(b"-12.5"), d(true, 125, 1));
        assert_eq!(plain_decimal(b"+0.250"), d(false, 250, 3));
        assert_eq!(plain_decimal(b"7"), d(false, 7, 0));
        assert_eq!(plain_decimal(b"7."), d(false, 7, 0));
        assert_eq!(plain_decimal(b".5"), d(false, 5, 1));
        assert_eq!(
            plain_decimal(b"1234567890123456789"),
            d(false, 1_234_567_890_123_456_789, 0)
        );
        for refused in [
            &b""[..],
            b"-",
            b".",
            b"1e5",
            b"1.2.3",
            b"inf",
            b"nan",
            b"--1",
            b"12345678901234567890",
        ] {
            assert_eq!(plain_decimal(refused), None, "{refused:?}");
        }
    }
}
