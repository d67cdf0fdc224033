//! The referee's geometry: where the ball is on or off the field, the goal test, the penalty
//! areas, halves and the spots set pieces are taken from (`SoccerRuleAspect`,
//! `BallStateAspect`, `goal.rsg`).

use physics::Vec3;

use crate::config::SimConfig;
use protocol::Side;

/// An axis-aligned rectangle on the ground.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Area {
    /// Smallest x and y.
    pub min: [f64; 2],
    /// Largest x and y.
    pub max: [f64; 2],
}

impl Area {
    /// Whether the ground point under `p` lies inside (borders included).
    pub fn contains(&self, p: &Vec3) -> bool {
        p.x >= self.min[0] && p.x <= self.max[0] && p.y >= self.min[1] && p.y <= self.max[1]
    }
}

/// The field dimensions the rules need, taken from the configuration once.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Pitch {
    /// Half the field length (m).
    pub half_length: f64,
    /// Half the field width (m).
    pub half_width: f64,
    /// Half the goal width (m).
    pub goal_half_width: f64,
    /// Goal depth behind the line (m).
    pub goal_depth: f64,
    /// Goal height (m).
    pub goal_height: f64,
    /// Ball radius (m).
    pub ball_radius: f64,
    /// Penalty area depth from the goal line (m).
    pub penalty_length: f64,
    /// Half the penalty area's width (m): (PenaltyWidth + GoalWidth) / 2.
    pub penalty_half_width: f64,
    /// The distance opponents keep at set pieces, also the centre circle's radius (m).
    pub free_kick_distance: f64,
    /// Where cleared players are put: this far from the ball or area (m).
    pub free_kick_move_dist: f64,
    /// How far in front of its goal line a goal kick is taken (m).
    pub goal_kick_dist: f64,
}

/// The slack of the original's on-field test beyond a ball fully over the line (m).
const OUT_SLACK: f64 = 0.001;

impl Pitch {
    /// The pitch of `config`.
    pub fn new(config: &SimConfig) -> Pitch {
        Pitch {
            half_length: config.field_length / 2.0,
            half_width: config.field_width / 2.0,
            goal_half_width: config.goal_width / 2.0,
            goal_depth: config.goal_depth,
            goal_height: config.goal_height,
            ball_radius: config.ball_radius,
            penalty_length: config.penalty_length,
            penalty_half_width: (config.penalty_width + config.goal_width) / 2.0,
            free_kick_distance: config.free_kick_distance,
            free_kick_move_dist: config.free_kick_move_dist,
            goal_kick_dist: config.goal_kick_dist,
        }
    }

    /// Whether the ball is still in play: it is out only once completely over a line.
    pub fn ball_on_field(&self, ball: &Vec3) -> bool {
        let r = self.ball_radius + OUT_SLACK;
        ball.x.abs() < self.half_length + r && ball.y.abs() < self.half_width + r
    }

    /// Whether the ball is over a goal line (rather than a side line).
    pub fn over_goal_line(&self, ball: &Vec3) -> bool {
        ball.x.abs() >= self.half_length + self.ball_radius
    }

    /// The team that scored, if the ball is in a goal: inside the goal's box (its depth and width
    /// less the ball's diameter, the full height, as `goal.rsg`'s recorder box), or, as the
    /// original's fallback for a fast ball, completely past the line with its straight-line path
    /// (back along `velocity`) crossing the line between the posts and under the bar.
    pub fn scoring_team(&self, ball: &Vec3, velocity: &Vec3) -> Option<Side> {
        let (goal_of, sign) = if ball.x > 0.0 {
            (Side::Right, 1.0)
        } else {
            (Side::Left, -1.0)
        };
        let scorer = goal_of.opponent();
        let depth = ball.x * sign - self.half_length;
        let r = self.ball_radius;
        let in_box = depth >= r
            && depth <= self.goal_depth - r
            && ball.y.abs() <= self.goal_half_width - r
            && ball.z >= 0.0
            && ball.z <= self.goal_height;
        if in_box {
            return Some(scorer);
        }
        if depth <= r || velocity.x * sign <= 1e-9 {
            return None;
        }
        // Back along the velocity to the goal line.
        let back = depth / (velocity.x * sign);
        let y = ball.y - velocity.y * back;
        let z = ball.z - velocity.z * back;
        (y.abs() < self.goal_half_width && z < self.goal_height).then_some(scorer)
    }

    /// The penalty area in front of `side`'s goal.
    pub fn penalty_area(&self, side: Side) -> Area {
        let line = -side.sign() * self.half_length;
        let front = -side.sign() * (self.half_length - self.penalty_length);
        Area {
            min: [line.min(front), -self.penalty_half_width],
            max: [line.max(front), self.penalty_half_width],
        }
    }

    /// The half `side` defends, extended 10 m beyond the lines (as the original's boxes).
    pub fn own_half(&self, side: Side) -> Area {
        let far = -side.sign() * (self.half_length + 10.0);
        Area {
            min: [far.min(0.0), -self.half_width - 10.0],
            max: [far.max(0.0), self.half_width + 10.0],
        }
    }

    /// The centre spot with the ball resting on it.
    pub fn centre_spot(&self) -> Vec3 {
        Vec3::new(0.0, 0.0, self.ball_radius)
    }

    /// Where `attackers` take a corner: on the goal line of the goal they attack, half-way
    /// between the post and the corner, on the ball's side.
    pub fn corner_spot(&self, attackers: Side, ball: &Vec3) -> Vec3 {
        let r = self.ball_radius;
        let y = (self.half_width + self.goal_half_width) / 2.0 - r;
        Vec3::new(
            attackers.sign() * (self.half_length - r),
            if ball.y < 0.0 { -y } else { y },
            r,
        )
    }

    /// Where `defenders` take a goal kick: `GoalKickDist` in front of their goal.
    pub fn goal_kick_spot(&self, defenders: Side) -> Vec3 {
        Vec3::new(
            -defenders.sign() * (self.half_length - self.goal_kick_dist),
            0.0,
            self.ball_radius,
        )
    }

    /// Where a kick-in is taken: on the side line at the ball's last position in the field.
    pub fn kick_in_spot(&self, last_in_field: &Vec3) -> Vec3 {
        let r = self.ball_radius;
        let y = self.half_width - r;
        Vec3::new(
            last_in_field
                .x
                .clamp(-self.half_length + r, self.half_length - r),
            if last_in_field.y < 0.0 { -y } else { y },
            r,
        )
    }

    /// Where a free kick is taken for a foul at `ball`: the ball's spot inside the field.
    pub fn free_kick_spot(&self, ball: &Vec3) -> Vec3 {
        let r = self.ball_radius;
        Vec3::new(
            ball.x.clamp(-self.half_length + r, self.half_length - r),
            ball.y.clamp(-self.half_width + r, self.half_width - r),
            r,
        )
    }

    /// Where a dropped ball goes: `ball` with y clamped into the field and, inside a penalty
    /// area, moved to that area's front corner on its side.
    pub fn drop_ball_spot(&self, ball: &Vec3) -> Vec3 {
        let mut p = Vec3::new(
            ball.x.clamp(-self.half_length, self.half_length),
            ball.y.clamp(-self.half_width, self.half_width),
            self.ball_radius,
        );
        for side in [Side::Left, Side::Right] {
            if self.penalty_area(side).contains(&p) {
                p.x = -side.sign() * (self.half_length - self.penalty_length);
                p.y = if p.y < 0.0 {
                    -self.penalty_half_width
                } else {
                    self.penalty_half_width
                };
            }
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pitch() -> Pitch {
        Pitch::new(&SimConfig::default())
    }

    #[test]
    fn the_ball_is_out_only_when_completely_over_the_line() {
        let p = pitch();
        assert!(p.ball_on_field(&Vec3::new(15.04, 0.0, 0.042)));
        assert!(!p.ball_on_field(&Vec3::new(15.044, 0.0, 0.042)));
        assert!(p.ball_on_field(&Vec3::new(0.0, -10.042, 0.042)));
        assert!(!p.ball_on_field(&Vec3::new(0.0, -10.05, 0.042)));
        assert!(p.over_goal_line(&Vec3::new(-15.05, 3.0, 0.0)));
        assert!(!p.over_goal_line(&Vec3::new(-14.0, 10.5, 0.0)));
    }

    #[test]
    fn a_goal_needs_the_ball_inside_the_box_or_a_path_between_the_posts() {
        let p = pitch();
        let still = Vec3::zeros();
        // Inside the right goal: the left team scored.
        assert_eq!(
            p.scoring_team(&Vec3::new(15.2, 0.5, 0.042), &still),
            Some(Side::Left)
        );
        assert_eq!(
            p.scoring_team(&Vec3::new(-15.2, -0.9, 0.3), &still),
            Some(Side::Right)
        );
        // On the line, beside the posts, over the bar: no goal.
        assert_eq!(p.scoring_team(&Vec3::new(15.03, 0.0, 0.042), &still), None);
        assert_eq!(p.scoring_team(&Vec3::new(15.2, 1.2, 0.042), &still), None);
        assert_eq!(p.scoring_team(&Vec3::new(15.2, 0.0, 0.9), &still), None);
        // Beyond the box (a fast ball past the net's depth) but on a path between the posts.
        let fast = Vec3::new(20.0, 0.0, 0.0);
        assert_eq!(
            p.scoring_team(&Vec3::new(15.7, 0.3, 0.042), &fast),
            Some(Side::Left)
        );
        // The same spot reached from beside the post.
        let wide = Vec3::new(1.0, -4.0, 0.0);
        assert_eq!(p.scoring_team(&Vec3::new(15.7, 0.3, 0.042), &wide), None);
    }

    #[test]
    fn set_piece_spots_follow_the_rules() {
        let p = pitch();
        let r = 0.042;
        let corner = p.corner_spot(Side::Left, &Vec3::new(15.5, -4.0, 0.0));
        assert!((corner - Vec3::new(15.0 - r, -(5.525 - r), r)).norm() < 1e-9);
        assert!((p.goal_kick_spot(Side::Right) - Vec3::new(14.0, 0.0, r)).norm() < 1e-9);
        assert!((p.goal_kick_spot(Side::Left) - Vec3::new(-14.0, 0.0, r)).norm() < 1e-9);
        let kick_in = p.kick_in_spot(&Vec3::new(3.0, 9.9, 0.1));
        assert!((kick_in - Vec3::new(3.0, 10.0 - r, r)).norm() < 1e-9);
        let dropped = p.drop_ball_spot(&Vec3::new(-14.0, 1.0, 0.3));
        assert!((dropped - Vec3::new(-13.2, 3.0, r)).norm() < 1e-9);
        let dropped = p.drop_ball_spot(&Vec3::new(4.0, -12.0, 0.3));
        assert!((dropped - Vec3::new(4.0, -10.0, r)).norm() < 1e-9);
    }

    #[test]
    fn areas_and_halves_belong_to_their_side() {
        let p = pitch();
        let left_area = p.penalty_area(Side::Left);
        assert!(left_area.contains(&Vec3::new(-14.0, 2.9, 0.3)));
        assert!(!left_area.contains(&Vec3::new(-13.0, 0.0, 0.3)));
        assert!(!left_area.contains(&Vec3::new(14.0, 0.0, 0.3)));
        assert!(
            p.penalty_area(Side::Right)
                .contains(&Vec3::new(14.0, -3.0, 0.3))
        );
        assert!(p.own_half(Side::Left).contains(&Vec3::new(-20.0, 0.0, 0.0)));
        assert!(!p.own_half(Side::Left).contains(&Vec3::new(0.1, 0.0, 0.0)));
        assert!(p.own_half(Side::Right).contains(&Vec3::new(0.1, 0.0, 0.0)));
    }
}
