//! Firing order and the switching law of the hybrid model (Eq 5.2 generalised to N
//! cylinders): the active subsystem changes every `720 / N` crank degrees, in firing order,
//! starting with cylinder 1's firing TDC at cycle angle `tdc_offset_deg`.

use core::fmt;

/// Largest number of cylinders the simulator accepts.
pub const MAX_CYLINDERS: usize = 16;

/// A firing order: a permutation of cylinder numbers `1..=N` beginning anywhere.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FiringOrder(Vec<u8>);

/// Why a firing order was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FiringOrderError {
    /// Not a `-` or `,` separated list of numbers.
    Syntax,
    /// Fewer than 1 or more than [`MAX_CYLINDERS`] cylinders.
    Count,
    /// Not a permutation of `1..=N` (a number missing, repeated or out of range).
    NotPermutation,
}

impl fmt::Display for FiringOrderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FiringOrderError::Syntax => "firing order must look like 1-3-4-2",
            FiringOrderError::Count => "firing order must name 1 to 16 cylinders",
            FiringOrderError::NotPermutation => {
                "firing order must name every cylinder 1..N exactly once"
            }
        })
    }
}

impl std::error::Error for FiringOrderError {}

impl FiringOrder {
    /// Checks that `order` is a permutation of `1..=order.len()`.
    pub fn new(order: Vec<u8>) -> Result<Self, FiringOrderError> {
        if order.is_empty() || order.len() > MAX_CYLINDERS {
            return Err(FiringOrderError::Count);
        }
        let mut seen = [false; MAX_CYLINDERS];
        for &c in &order {
            let i = usize::from(c);
            if i == 0 || i > order.len() || seen[i - 1] {
                return Err(FiringOrderError::NotPermutation);
            }
            seen[i - 1] = true;
        }
        Ok(FiringOrder(order))
    }

    /// Parses `"1-3-4-2"` (or `"1,3,4,2"`).
    pub fn parse(s: &str) -> Result<Self, FiringOrderError> {
        let order = s
            .trim()
            .split(['-', ','])
            .map(|p| p.trim().parse::<u8>().map_err(|_| FiringOrderError::Syntax))
            .collect::<Result<Vec<_>, _>>()?;
        Self::new(order)
    }

    /// `1-2-..-N`, the order used when none is given.
    pub fn sequential(n: u8) -> Result<Self, FiringOrderError> {
        Self::new((1..=n).collect())
    }

    /// A common production firing order for `n` cylinders (3: 1-2-3, 4: 1-3-4-2,
    /// 5: 1-2-4-5-3, 6: 1-5-3-6-2-4, 8: 1-8-4-3-6-5-7-2), else sequential.
    pub fn common(n: u8) -> Result<Self, FiringOrderError> {
        let v: &[u8] = match n {
            4 => &[1, 3, 4, 2],
            5 => &[1, 2, 4, 5, 3],
            6 => &[1, 5, 3, 6, 2, 4],
            8 => &[1, 8, 4, 3, 6, 5, 7, 2],
            _ => return Self::sequential(n),
        };
        Self::new(v.to_vec())
    }

    /// Number of cylinders `N`.
    pub fn cylinders(&self) -> usize {
        self.0.len()
    }

    /// The cylinder numbers in firing order.
    pub fn as_slice(&self) -> &[u8] {
        &self.0
    }

    /// Stroke length `720 / N` crank degrees (Eq 5.2: `4 pi / N`).
    pub fn stroke_deg(&self) -> f64 {
        720.0 / self.0.len() as f64
    }

    /// Cycle angle (0..720) of the firing TDC of the cylinder at firing position `slot`
    /// when cylinder 1's is at `tdc_offset_deg` (Eq 5.2: one switch every `720 / N`).
    pub fn tdc_cycle_deg(&self, slot: usize, tdc_offset_deg: f64) -> f64 {
        let first = self.0.iter().position(|&c| c == 1).unwrap_or(0);
        let k = (slot + self.0.len() - first) % self.0.len();
        (tdc_offset_deg + k as f64 * self.stroke_deg()).rem_euclid(720.0)
    }
}

impl fmt::Display for FiringOrder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, c) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str("-")?;
            }
            write!(f, "{c}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_validates() {
        let f = FiringOrder::parse("1-3-4-2").unwrap();
        assert_eq!(f.as_slice(), &[1, 3, 4, 2]);
        assert_eq!(f.to_string(), "1-3-4-2");
        assert_eq!(
            FiringOrder::parse("1-3-3-2"),
            Err(FiringOrderError::NotPermutation)
        );
        assert_eq!(
            FiringOrder::parse("1-5-3-2"),
            Err(FiringOrderError::NotPermutation)
        );
        assert_eq!(FiringOrder::parse("1-x"), Err(FiringOrderError::Syntax));
        assert_eq!(FiringOrder::parse(""), Err(FiringOrderError::Syntax));
        for n in [3u8, 4, 5, 6, 8, 10, 12] {
            assert_eq!(FiringOrder::common(n).unwrap().cylinders(), usize::from(n));
        }
    }

    #[test]
    fn tdc_angles_follow_firing_order() {
        let f = FiringOrder::parse("3-4-2-1").unwrap(); // starts anywhere
        // Cylinder 1 (slot 3) at 90, then 3 at 270, 4 at 450, 2 at 630.
        assert_eq!(f.tdc_cycle_deg(3, 90.0), 90.0);
        assert_eq!(f.tdc_cycle_deg(0, 90.0), 270.0);
        assert_eq!(f.tdc_cycle_deg(1, 90.0), 450.0);
        assert_eq!(f.tdc_cycle_deg(2, 90.0), 630.0);
        let five = FiringOrder::common(5).unwrap();
        assert!((five.tdc_cycle_deg(4, 700.0) - (700.0 + 576.0 - 720.0)).abs() < 1e-9);
    }
}
