//! Contact surface parameters of a geom and their per-pair mixing (rcssserver3d's ContactJointHandler).

/// Surface parameters of one geom. `None` means the mode is off for this geom. For a contact pair, a mode
/// both sides enable gets the mean of the two values; a mode only one side enables gets that value; a mode
/// neither side enables is off (protocol.md section 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceParams {
    /// Coulomb friction bound (a force bound on each friction row, as ODE without `dContactApprox1`);
    /// `f64::INFINITY` is rcssserver3d's value. The pair uses the mean.
    pub mu: f64,
    /// Soft ERP of the contact normal (otherwise the world ERP).
    pub soft_erp: Option<f64>,
    /// Soft CFM of the contact normal (otherwise the world CFM).
    pub soft_cfm: Option<f64>,
    /// Force-dependent slip: the CFM of both friction rows (otherwise the world CFM).
    pub slip: Option<f64>,
    /// Restitution and the minimum approach speed for it to apply: `(bounce, bounce_vel)`.
    pub bounce: Option<(f64, f64)>,
}

impl Default for SurfaceParams {
    fn default() -> Self {
        SurfaceParams {
            mu: f64::INFINITY,
            soft_erp: None,
            soft_cfm: None,
            slip: None,
            bounce: None,
        }
    }
}

fn mix(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(0.5 * x + 0.5 * y),
        (Some(x), None) | (None, Some(x)) => Some(x),
        (None, None) => None,
    }
}

impl SurfaceParams {
    /// rcssserver3d's robot parts (`contactjointhandler.rsg`, `touchperceptorhandler.rsg`): soft ERP 0.6,
    /// soft CFM 1e-4, slip 5e-3, no bounce.
    pub fn rcss_robot() -> SurfaceParams {
        SurfaceParams {
            soft_erp: Some(0.6),
            soft_cfm: Some(1e-4),
            slip: Some(5e-3),
            ..SurfaceParams::default()
        }
    }

    /// rcssserver3d's ball (`ball.rsg`): bounce 0.8 above 0.8 m/s, slip 0.6, soft ERP 0.5, soft CFM 0.05.
    pub fn rcss_ball() -> SurfaceParams {
        SurfaceParams {
            soft_erp: Some(0.5),
            soft_cfm: Some(0.05),
            slip: Some(0.6),
            bounce: Some((0.8, 0.8)),
            ..SurfaceParams::default()
        }
    }

    /// rcssserver3d's field plane as it acts (`soccer.rsg`, the pair table of protocol.md section 6):
    /// soft ERP 0.2; the soft CFM mode is never switched on (the rsg calls the value setter with `true`);
    /// slip as in the table (robot-ground 5e-3, ball-ground 0.3025 = mean of 0.6 and 5e-3); no bounce.
    pub fn rcss_ground() -> SurfaceParams {
        SurfaceParams {
            soft_erp: Some(0.2),
            soft_cfm: None,
            slip: Some(5e-3),
            ..SurfaceParams::default()
        }
    }

    /// The surface of a contact between geoms with surfaces `a` and `b` (symmetric).
    pub fn mix(a: &SurfaceParams, b: &SurfaceParams) -> SurfaceParams {
        let bounce = match (a.bounce, b.bounce) {
            (Some((ea, va)), Some((eb, vb))) => Some((0.5 * ea + 0.5 * eb, 0.5 * va + 0.5 * vb)),
            (Some(x), None) | (None, Some(x)) => Some(x),
            (None, None) => None,
        };
        SurfaceParams {
            mu: 0.5 * a.mu + 0.5 * b.mu,
            soft_erp: mix(a.soft_erp, b.soft_erp),
            soft_cfm: mix(a.soft_cfm, b.soft_cfm),
            slip: mix(a.slip, b.slip),
            bounce,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixing_reproduces_the_rcssserver3d_pair_table() {
        let (robot, ball, ground) = (
            SurfaceParams::rcss_robot(),
            SurfaceParams::rcss_ball(),
            SurfaceParams::rcss_ground(),
        );
        let rg = SurfaceParams::mix(&robot, &ground);
        assert!((rg.soft_erp.unwrap() - 0.4).abs() < 1e-12);
        assert_eq!(rg.soft_cfm, Some(1e-4));
        assert!((rg.slip.unwrap() - 5e-3).abs() < 1e-15);
        assert_eq!(rg.bounce, None);
        let bg = SurfaceParams::mix(&ball, &ground);
        assert!((bg.soft_erp.unwrap() - 0.35).abs() < 1e-12);
        assert_eq!(bg.soft_cfm, Some(0.05));
        assert!((bg.slip.unwrap() - 0.3025).abs() < 1e-12);
        assert_eq!(bg.bounce, Some((0.8, 0.8)));
        let rb = SurfaceParams::mix(&robot, &ball);
        assert!((rb.soft_erp.unwrap() - 0.55).abs() < 1e-12);
        assert!((rb.soft_cfm.unwrap() - (1e-4 + 0.05) / 2.0).abs() < 1e-15);
        assert_eq!(rb.bounce, Some((0.8, 0.8)));
        assert!(rb.mu.is_infinite());
    }
}
