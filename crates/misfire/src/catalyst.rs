//! Catalyst-damage misfire rate over engine speed and load: CARB 13 CCR
//! 1968.2(e)(3.2.1) asks the manufacturer to determine "the percentage of misfire evaluated in
//! 200 revolution increments ... that would cause catalyst damage" for each speed and load in
//! the operating range; a manufacturer stores it as a table over speed and load. The lower the
//! exhaust temperature (low speed, light load), the more unburnt mixture the catalyst tolerates.
//!
//! [`CatalystTable`] is that table: rates in per mille of combustions at grid points of engine
//! speed (rpm) and load (per mille of full load), bilinearly interpolated between them and held
//! at the edges. `no_std`, integers only.

/// Grid points on the speed axis.
pub const SPEED_POINTS: usize = 5;
/// Grid points on the load axis.
pub const LOAD_POINTS: usize = 4;

/// A catalyst-damage misfire-rate table over speed and load.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CatalystTable {
    /// Engine speeds of the grid, rpm, strictly increasing.
    pub rpm: [u16; SPEED_POINTS],
    /// Loads of the grid, per mille of full load, strictly increasing.
    pub load_permille: [u16; LOAD_POINTS],
    /// `rate_permille[i][j]`: the catalyst-damage misfire rate at `rpm[i]`, `load_permille[j]`,
    /// per mille of the window's combustions.
    pub rate_permille: [[u16; LOAD_POINTS]; SPEED_POINTS],
}

impl Default for CatalystTable {
    /// An illustrative table for a 2.0 l four with a close-coupled catalyst (not a
    /// manufacturer's calibration, which comes from catalyst temperature tests): 25 % at idle
    /// and light load down to 5 % at 6000 rpm and full load, the shape of the published
    /// catalyst-temperature limits (exhaust heat rises with speed and load).
    fn default() -> Self {
        CatalystTable {
            rpm: [800, 2000, 3000, 4000, 6000],
            load_permille: [200, 400, 700, 1000],
            rate_permille: [
                [250, 220, 180, 150],
                [220, 180, 140, 110],
                [180, 140, 110, 90],
                [150, 120, 90, 70],
                [120, 90, 70, 50],
            ],
        }
    }
}

/// Position of `x` on a strictly increasing axis: the cell's lower index and the fraction
/// (Q10) of the way to the next point; held at the ends.
fn locate<const K: usize>(axis: &[u16; K], x: u16) -> (usize, u32) {
    if x <= axis[0] {
        return (0, 0);
    }
    for i in 0..K - 1 {
        let (a, b) = (axis[i], axis[i + 1]);
        if x < b {
            let span = u32::from(b.saturating_sub(a)).max(1);
            return (i, (u32::from(x - a) << 10) / span);
        }
    }
    (K - 1, 0)
}

impl CatalystTable {
    /// Whether both axes increase strictly (a table that does not is not used).
    pub fn is_valid(&self) -> bool {
        self.rpm.windows(2).all(|w| w[0] < w[1])
            && self.load_permille.windows(2).all(|w| w[0] < w[1])
    }

    /// The catalyst-damage rate at `rpm` and `load_permille`, per mille (bilinear between the
    /// grid points, the edge values outside the grid).
    pub fn rate_permille(&self, rpm: u16, load_permille: u16) -> u16 {
        let (i, fi) = locate(&self.rpm, rpm);
        let (j, fj) = locate(&self.load_permille, load_permille);
        let i1 = (i + 1).min(SPEED_POINTS - 1);
        let j1 = (j + 1).min(LOAD_POINTS - 1);
        let r = |a: usize, b: usize| u32::from(self.rate_permille[a][b]);
        let lerp = |x: u32, y: u32, f: u32| (x * (1024 - f) + y * f) >> 10;
        let lo = lerp(r(i, j), r(i, j1), fj);
        let hi = lerp(r(i1, j), r(i1, j1), fj);
        lerp(lo, hi, fi) as u16
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_points_are_exact_and_cells_interpolate() {
        let t = CatalystTable::default();
        assert!(t.is_valid());
        assert_eq!(t.rate_permille(800, 200), 250);
        assert_eq!(t.rate_permille(6000, 1000), 50);
        assert_eq!(t.rate_permille(3000, 700), 110);
        // Half-way between 2000 and 3000 rpm at load 0.4: (180 + 140) / 2.
        assert_eq!(t.rate_permille(2500, 400), 160);
        // Half-way on both axes between (4000, 700) = 90, (4000, 1000) = 70, (6000, 700) = 70,
        // (6000, 1000) = 50: 70.
        assert_eq!(t.rate_permille(5000, 850), 70);
        // Held outside the grid.
        assert_eq!(t.rate_permille(300, 0), 250);
        assert_eq!(t.rate_permille(9000, 1500), 50);
    }

    #[test]
    fn the_rate_falls_with_speed_and_load() {
        let t = CatalystTable::default();
        for load in (0..=1000).step_by(50) {
            let mut prev = u16::MAX;
            for rpm in (500..=7000).step_by(100) {
                let r = t.rate_permille(rpm, load);
                assert!(r <= prev, "{rpm} rpm, load {load}: {r} > {prev}");
                prev = r;
            }
        }
        let mut bad = t;
        bad.rpm[2] = bad.rpm[1];
        assert!(!bad.is_valid());
    }
}
