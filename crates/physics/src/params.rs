//! World-wide parameters (rcssserver3d's values by default).

use crate::Vec3;

/// ODE's auto-disable: a body whose linear and angular speeds stay below the thresholds for `idle_steps`
/// consecutive steps (and `idle_time` seconds) is frozen (velocities zeroed, not stepped) until something
/// enabled touches it or the user moves it. rcssserver3d turns this on with ODE's default thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoDisable {
    /// Linear speed threshold in m/s (ODE default 0.01).
    pub linear_threshold: f64,
    /// Angular speed threshold in rad/s (ODE default 0.01).
    pub angular_threshold: f64,
    /// Consecutive idle steps before disabling (ODE default 10).
    pub idle_steps: u32,
    /// Idle time in seconds before disabling (ODE default 0).
    pub idle_time: f64,
}

impl Default for AutoDisable {
    fn default() -> Self {
        AutoDisable {
            linear_threshold: 0.01,
            angular_threshold: 0.01,
            idle_steps: 10,
            idle_time: 0.0,
        }
    }
}

/// Parameters of a [`crate::World`]. `Default` gives rcssserver3d's settings (protocol.md section 6).
#[derive(Debug, Clone, PartialEq)]
pub struct WorldParams {
    /// Gravity acceleration (m/s^2); rcssserver3d: (0, 0, -9.81).
    pub gravity: Vec3,
    /// Global error reduction parameter; ODE default 0.2 (rcssserver3d does not set it).
    pub erp: f64,
    /// Global constraint force mixing; rcssserver3d sets 1e-5.
    pub cfm: f64,
    /// Depth a contact may sink before ERP pushes back (ODE's contact surface layer); 0.001.
    pub contact_surface_layer: f64,
    /// Most contact points generated per geom pair; rcssserver3d uses 4.
    pub max_contacts_per_pair: usize,
    /// Auto-disable settings; `None` keeps every body awake. rcssserver3d enables ODE's defaults.
    pub auto_disable: Option<AutoDisable>,
    /// Apply the explicit gyroscopic torque `-w x (I w)` like ODE's default gyroscopic mode.
    pub gyroscopic: bool,
    /// Solve islands whose joints form a tree (contacts only with the static world) by the linear-time
    /// articulated elimination (`solver::tree`; on by default). It solves the same system as the general
    /// sparse block LDL^T, every row with its CFM, to rounding; `false`, and every other island (a ball
    /// between two robots' feet, robots touching), use the block LDL^T.
    pub tree_solver: bool,
}

impl Default for WorldParams {
    fn default() -> Self {
        WorldParams {
            gravity: Vec3::new(0.0, 0.0, -9.81),
            erp: 0.2,
            cfm: 1e-5,
            contact_surface_layer: 0.001,
            max_contacts_per_pair: 4,
            auto_disable: Some(AutoDisable::default()),
            gyroscopic: true,
            tree_solver: true,
        }
    }
}
