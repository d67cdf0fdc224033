//! The rules and field as configured: the `naosoccersim.rb` values that the game uses, with the
//! original's defaults.

/// Field, ball and rule settings (immutable once the simulation is built).
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Seed of every random draw (beam noise, vision noise and calibration).
    pub seed: u64,
    /// Field length along x (m).
    pub field_length: f64,
    /// Field width along y (m).
    pub field_width: f64,
    /// Goal width (m).
    pub goal_width: f64,
    /// Goal depth (m).
    pub goal_depth: f64,
    /// Goal height (m).
    pub goal_height: f64,
    /// Radius of a player for positioning; also the beam height of the torso centre (m).
    pub agent_radius: f64,
    /// Ball radius (m).
    pub ball_radius: f64,
    /// Beam noise on x and y: U(-n, n) m.
    pub beam_noise_xy: f64,
    /// Beam noise on the angle: U(-n, n) degrees.
    pub beam_noise_angle: f64,
    /// Beam anywhere (no clamping to the own half).
    pub start_any_field_position: bool,
    /// `GS` reports `sl` and `sr`.
    pub report_score: bool,
    /// `hear` carries the speaker's team name.
    pub label_messages: bool,
    /// Length of a half (s).
    pub half_time: f64,
    /// Players per team.
    pub max_players_per_team: u32,
    /// Most robots of one type in a team.
    pub max_robot_type_count: u32,
    /// Least number of distinct robot types in a full team (checked only when the team is full).
    pub min_robot_types_count: u32,
    /// Most robots of the two most used types together in a team.
    pub max_sum_two_robot_types: u32,
    /// Add vision noise (the NAO's `addNoise true`).
    pub vision_noise: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            seed: 0,
            field_length: 30.0,
            field_width: 20.0,
            goal_width: 2.1,
            goal_depth: 0.6,
            goal_height: 0.8,
            agent_radius: 0.4,
            ball_radius: 0.042,
            beam_noise_xy: 0.05,
            beam_noise_angle: 10.0,
            start_any_field_position: false,
            report_score: true,
            label_messages: true,
            half_time: 300.0,
            max_players_per_team: 11,
            max_robot_type_count: 7,
            min_robot_types_count: 3,
            max_sum_two_robot_types: 9,
            vision_noise: true,
        }
    }
}
