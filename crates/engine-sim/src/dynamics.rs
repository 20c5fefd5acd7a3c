//! Which engine dynamics a run uses: the thesis's switched linear model (chapter 5,
//! Eq 5.16) or the physical torque balance of the crankshaft (Rizzoni 1989; Kiencke and
//! Nielsen, *Automotive Control Systems*, engine dynamics chapter).

use crate::physical::PhysicalParams;

/// The dynamics of the simulated crankshaft.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Dynamics {
    /// The thesis's hybrid model, Eq 5.16 `m v'' + k2 v' + k3 v = u`, mapped onto crank
    /// speed with one fixed scale (see [`crate::engine`]). The default: the thesis
    /// reproduction.
    #[default]
    Thesis,
    /// The crank-angle-domain torque balance
    /// `d/dtheta (J_eff(theta) w^2 / 2) = sum_i T_gas,i - T_friction(w) - T_load`, with
    /// the slider-crank inertia of the reciprocating masses in `J_eff` (see
    /// [`crate::torque`]).
    TorqueBalance(PhysicalParams),
}
