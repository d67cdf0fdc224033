//! The automatic referee's fouls (`ProcessAgentState`, `AnalyseFouls`): fallen players
//! (incapable), too many defenders in their own penalty area (illegal defence), touch groups
//! larger than allowed (touching) and running into an opponent (charging), and the penalty: the
//! offender is held in the air for `FoulHoldTime`, then put down at a free spot beside the field
//! in its own half.

use physics::Vec3;

use super::pitch::Pitch;
use super::situation::{Order, PlayerSnapshot, Situation};
use crate::CYCLE;
use crate::config::SimConfig;
use crate::game::FoulKind;
use crate::ids::AgentId;
use protocol::Side;

/// Torso heights of the original's player states (m).
const NOT_STANDING_HEIGHT: f64 = 0.25;
const ON_GROUND_HEIGHT: f64 = 0.15;
/// Cycles a player must stand before its fallen counters are forgotten.
const STANDING_RESET_CYCLES: u32 = 25;

/// What the referee remembers of one player.
#[derive(Clone, Debug, PartialEq)]
pub struct PlayerRecord {
    /// The player.
    pub agent: AgentId,
    /// Consecutive-ish cycles not standing (reset after standing a while).
    pub not_standing: u32,
    /// Cycles lying on the ground (reset likewise).
    pub on_ground: u32,
    /// Consecutive cycles standing.
    pub standing: u32,
    /// The cycle it entered its own penalty area (while inside).
    pub in_own_area_since: Option<u64>,
    /// The cycle its current contact with other players began (while touching).
    pub touching_since: Option<u64>,
    /// A penalty being served.
    pub penalty: Option<Penalty>,
    /// No charging foul against it before this game time (s).
    pub charging_immune_until: f64,
    /// No new self-collision foul before this cycle (its joints are frozen or thawing).
    pub frozen_until: u64,
}

impl PlayerRecord {
    fn new(agent: AgentId) -> PlayerRecord {
        PlayerRecord {
            agent,
            not_standing: 0,
            on_ground: 0,
            standing: 0,
            in_own_area_since: None,
            touching_since: None,
            penalty: None,
            charging_immune_until: f64::NEG_INFINITY,
            frozen_until: 0,
        }
    }
}

/// A penalised player held in the air until `release_cycle`.
#[derive(Clone, Debug, PartialEq)]
pub struct Penalty {
    /// Where it is held (m).
    pub held_at: Vec3,
    /// The cycle it is put down.
    pub release_cycle: u64,
}

/// A foul found this cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct FoulEvent {
    /// What.
    pub kind: FoulKind,
    /// By whom.
    pub agent: AgentId,
}

/// Two opponents in contact, and since when.
#[derive(Clone, Debug, PartialEq)]
struct Collision {
    pair: (AgentId, AgentId),
    since: u64,
    judged: bool,
}

/// The foul bookkeeping of all players.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FoulReferee {
    records: Vec<PlayerRecord>,
    collisions: Vec<Collision>,
}

impl FoulReferee {
    /// The record of `agent`, if it has been seen.
    pub fn record(&self, agent: AgentId) -> Option<&PlayerRecord> {
        self.records.iter().find(|r| r.agent == agent)
    }

    /// Whether `agent` is serving a penalty.
    pub fn is_penalised(&self, agent: AgentId) -> bool {
        self.record(agent).is_some_and(|r| r.penalty.is_some())
    }

    /// Updates the player states and returns this cycle's fouls (when `judge` is false, e.g.
    /// while the game is paused, only the states are tracked).
    pub fn analyse(
        &mut self,
        situation: &Situation,
        config: &SimConfig,
        pitch: &Pitch,
        cycle: u64,
        game_time: f64,
        judge: bool,
    ) -> Vec<FoulEvent> {
        self.records.retain(|r| situation.player(r.agent).is_some());
        for p in &situation.players {
            if self.record(p.agent).is_none() {
                self.records.push(PlayerRecord::new(p.agent));
            }
        }
        self.track_states(situation, pitch, cycle);
        let mut fouls = Vec::new();
        if !judge {
            return fouls;
        }
        self.incapable(situation, config, &mut fouls);
        self.illegal_defence(situation, config, &mut fouls);
        self.touching(situation, config, pitch, &mut fouls);
        if config.use_charging {
            self.charging(situation, config, cycle, game_time, &mut fouls);
        }
        if config.foul_on_self_collisions {
            self.self_collision(situation, cycle, &mut fouls);
        }
        fouls.retain(|f| !self.is_penalised(f.agent));
        let mut seen = Vec::new();
        fouls.retain(|f| {
            let first = !seen.contains(&f.agent);
            seen.push(f.agent);
            first
        });
        fouls
    }

    fn track_states(&mut self, situation: &Situation, pitch: &Pitch, cycle: u64) {
        for record in &mut self.records {
            let Some(p) = situation.player(record.agent) else {
                continue;
            };
            let z = p.torso.z;
            if z < NOT_STANDING_HEIGHT {
                record.not_standing += 1;
                record.standing = 0;
                if z < ON_GROUND_HEIGHT && p.torso.y.abs() < pitch.half_width + 0.1 {
                    record.on_ground += 1;
                }
            } else {
                record.standing += 1;
                if record.standing > STANDING_RESET_CYCLES {
                    record.not_standing = 0;
                    record.on_ground = 0;
                }
            }
            let inside = pitch.penalty_area(p.side).contains(&p.torso);
            record.in_own_area_since = match (inside, record.in_own_area_since) {
                (true, None) => Some(cycle),
                (true, since) => since,
                (false, _) => None,
            };
            let touching = situation
                .player_contacts
                .iter()
                .any(|(a, b)| *a == record.agent || *b == record.agent);
            record.touching_since = match (touching, record.touching_since) {
                (true, None) => Some(cycle),
                (true, since) => since,
                (false, _) => None,
            };
        }
    }

    /// Fallen too long: on the ground over `GroundMaxTime` or not standing over
    /// `NotStandingMaxTime` (the goalie has its own, longer limits).
    fn incapable(&self, situation: &Situation, config: &SimConfig, fouls: &mut Vec<FoulEvent>) {
        for record in &self.records {
            let Some(p) = situation.player(record.agent) else {
                continue;
            };
            let (ground, not_standing) = if p.unum == 1 {
                (
                    config.goalie_ground_max_time,
                    config.goalie_not_standing_max_time,
                )
            } else {
                (config.ground_max_time, config.not_standing_max_time)
            };
            let over = |cycles: u32, limit: f64| cycles as f64 * CYCLE > limit;
            if over(record.on_ground, ground) || over(record.not_standing, not_standing) {
                fouls.push(FoulEvent {
                    kind: FoulKind::Incapable,
                    agent: record.agent,
                });
            }
        }
    }

    /// More than `MaxPlayersInsideOwnArea` of a team in their own penalty area: the one who
    /// came in last goes.
    fn illegal_defence(
        &self,
        situation: &Situation,
        config: &SimConfig,
        fouls: &mut Vec<FoulEvent>,
    ) {
        for side in [Side::Left, Side::Right] {
            let inside: Vec<&PlayerRecord> = self
                .records
                .iter()
                .filter(|r| r.in_own_area_since.is_some() && r.penalty.is_none())
                .filter(|r| situation.player(r.agent).is_some_and(|p| p.side == side))
                .collect();
            if inside.len() as u32 <= config.max_players_inside_own_area {
                continue;
            }
            if let Some(newest) = inside.iter().max_by_key(|r| (r.in_own_area_since, r.agent)) {
                fouls.push(FoulEvent {
                    kind: FoulKind::IllegalDefence,
                    agent: newest.agent,
                });
            }
        }
    }

    /// A group of players touching each other (directly or through others) larger than
    /// `MaxTouchGroupSize`: the one who joined last goes, unless it is a goalie in its own
    /// penalty area.
    fn touching(
        &self,
        situation: &Situation,
        config: &SimConfig,
        pitch: &Pitch,
        fouls: &mut Vec<FoulEvent>,
    ) {
        for group in touch_groups(situation) {
            if group.len() as u32 <= config.max_touch_group_size {
                continue;
            }
            let offender = group
                .iter()
                .filter_map(|id| self.record(*id))
                .filter(|r| {
                    situation.player(r.agent).is_some_and(|p| {
                        !(p.unum == 1 && pitch.penalty_area(p.side).contains(&p.torso))
                    })
                })
                .max_by_key(|r| (r.touching_since, r.agent));
            if let Some(r) = offender {
                fouls.push(FoulEvent {
                    kind: FoulKind::Touching,
                    agent: r.agent,
                });
            }
        }
    }

    /// Running into an opponent: a contact that lasts `ChargingCollisionMinTime`, judged once,
    /// where one player moved into the other at `ChargingMinSpeed` or more while the other
    /// moved towards it slower than `ChargingMinCollisionSpeed`. A player going for the ball
    /// (within `ChargingMaxBallRulesDist` of it, moving within `ChargingMinBallSpeedAngle` of
    /// its direction) is not charging; a fouled-against player is immune for
    /// `ChargingImmunityTime`.
    fn charging(
        &mut self,
        situation: &Situation,
        config: &SimConfig,
        cycle: u64,
        game_time: f64,
        fouls: &mut Vec<FoulEvent>,
    ) {
        let opponents = |(a, b): &(AgentId, AgentId)| matches!((situation.player(*a), situation.player(*b)), (Some(pa), Some(pb)) if pa.side != pb.side);
        self.collisions
            .retain(|c| situation.player_contacts.contains(&c.pair));
        for pair in situation.player_contacts.iter().filter(|p| opponents(p)) {
            if !self.collisions.iter().any(|c| c.pair == *pair) {
                self.collisions.push(Collision {
                    pair: *pair,
                    since: cycle,
                    judged: false,
                });
            }
        }
        let min_cycles = (config.charging_collision_min_time / CYCLE).round() as u64;
        let mut charged = Vec::new();
        for collision in &mut self.collisions {
            if collision.judged || cycle - collision.since < min_cycles {
                continue;
            }
            collision.judged = true;
            let (Some(a), Some(b)) = (
                situation.player(collision.pair.0),
                situation.player(collision.pair.1),
            ) else {
                continue;
            };
            for (charger, victim) in [(a, b), (b, a)] {
                if charges(charger, victim, &situation.ball, config) {
                    charged.push((charger.agent, victim.agent));
                }
            }
        }
        for (charger, victim) in charged {
            let immune = self
                .record(victim)
                .is_some_and(|r| r.charging_immune_until > game_time);
            if immune {
                continue;
            }
            if let Some(r) = self.records.iter_mut().find(|r| r.agent == victim) {
                r.charging_immune_until = game_time + config.charging_immunity_time;
            }
            fouls.push(FoulEvent {
                kind: FoulKind::Charging,
                agent: charger,
            });
        }
    }

    /// Parts of a robot interpenetrating (as the simulation found them), unless its joints are
    /// still frozen from the last time.
    fn self_collision(&self, situation: &Situation, cycle: u64, fouls: &mut Vec<FoulEvent>) {
        for (agent, joints) in &situation.self_collisions {
            let free = self.record(*agent).is_some_and(|r| cycle >= r.frozen_until);
            if free && !joints.is_empty() {
                fouls.push(FoulEvent {
                    kind: FoulKind::SelfCollision,
                    agent: *agent,
                });
            }
        }
    }

    /// Freezes `agent`'s joints until `until` (no new self-collision foul before).
    pub fn freeze(&mut self, agent: AgentId, until: u64) {
        if let Some(r) = self.records.iter_mut().find(|r| r.agent == agent) {
            r.frozen_until = until;
        }
    }

    /// Starts `agent`'s penalty: lifted to `height` above its spot for `FoulHoldTime`.
    pub fn penalise(&mut self, agent: AgentId, at: &Vec3, height: f64, release_cycle: u64) {
        if let Some(r) = self.records.iter_mut().find(|r| r.agent == agent) {
            r.penalty = Some(Penalty {
                held_at: Vec3::new(at.x, at.y, height),
                release_cycle,
            });
            r.not_standing = 0;
            r.on_ground = 0;
            r.standing = 0;
            r.in_own_area_since = None;
            r.touching_since = None;
        }
    }

    /// Holds the penalised players in the air and puts down those whose time is up.
    pub fn serve_penalties(
        &mut self,
        situation: &Situation,
        config: &SimConfig,
        pitch: &Pitch,
        cycle: u64,
        orders: &mut Vec<Order>,
    ) {
        let held: Vec<AgentId> = self
            .records
            .iter()
            .filter(|r| r.penalty.is_some())
            .map(|r| r.agent)
            .collect();
        for agent in held {
            let Some(p) = situation.player(agent) else {
                continue;
            };
            let record = self
                .records
                .iter_mut()
                .find(|r| r.agent == agent)
                .expect("held players have a record");
            let penalty = record.penalty.clone().expect("filtered above");
            if cycle < penalty.release_cycle {
                orders.push(Order::MovePlayer {
                    agent,
                    torso: penalty.held_at,
                });
                continue;
            }
            record.penalty = None;
            let spot = safe_spot(p, situation, config, pitch);
            orders.push(Order::Reposition {
                agent,
                torso: spot,
                yaw: facing_the_field(p.side),
            });
        }
    }
}

/// Whether `charger` ran into `victim`.
fn charges(
    charger: &PlayerSnapshot,
    victim: &PlayerSnapshot,
    ball: &Vec3,
    config: &SimConfig,
) -> bool {
    let towards = Vec3::new(
        victim.torso.x - charger.torso.x,
        victim.torso.y - charger.torso.y,
        0.0,
    );
    let Some(direction) = towards.try_normalize(1e-9) else {
        return false;
    };
    let flat = |v: &Vec3| Vec3::new(v.x, v.y, 0.0);
    let charger_speed = flat(&charger.velocity).dot(&direction);
    let victim_speed = -flat(&victim.velocity).dot(&direction);
    if charger_speed < config.charging_min_speed
        || victim_speed >= config.charging_min_collision_speed
    {
        return false;
    }
    let to_ball = Vec3::new(ball.x - charger.torso.x, ball.y - charger.torso.y, 0.0);
    if to_ball.norm() <= config.charging_max_ball_rules_dist {
        let heading = flat(&charger.velocity);
        if heading.angle(&to_ball).to_degrees() <= config.charging_min_ball_speed_angle {
            return false;
        }
    }
    true
}

/// The groups of players connected by contacts (each with more than one member), members in
/// connection order.
pub fn touch_groups(situation: &Situation) -> Vec<Vec<AgentId>> {
    let ids: Vec<AgentId> = situation.players.iter().map(|p| p.agent).collect();
    let mut group: Vec<usize> = (0..ids.len()).collect();
    fn root(group: &mut [usize], mut i: usize) -> usize {
        while group[i] != i {
            group[i] = group[group[i]];
            i = group[i];
        }
        i
    }
    for (a, b) in &situation.player_contacts {
        let (Some(ia), Some(ib)) = (
            ids.iter().position(|x| x == a),
            ids.iter().position(|x| x == b),
        ) else {
            continue;
        };
        let (ra, rb) = (root(&mut group, ia), root(&mut group, ib));
        group[ra.max(rb)] = ra.min(rb);
    }
    let mut groups: Vec<Vec<AgentId>> = Vec::new();
    let mut roots: Vec<usize> = Vec::new();
    for (i, id) in ids.iter().enumerate() {
        let r = root(&mut group, i);
        match roots.iter().position(|x| *x == r) {
            Some(k) => groups[k].push(*id),
            None => {
                roots.push(r);
                groups.push(vec![*id]);
            }
        }
    }
    groups.retain(|g| g.len() > 1);
    groups
}

/// The heading of a team's players put back on the field: towards the opponents' goal.
pub fn facing_the_field(side: Side) -> f64 {
    match side {
        Side::Left => 0.0,
        Side::Right => std::f64::consts::PI,
    }
}

/// A free spot just outside the side line nearest to `player`, in its own half: tried from its
/// own x along the line, `2 AgentRadius` apart, up to `MaxNumSafeRepositionAttempts` times.
fn safe_spot(
    player: &PlayerSnapshot,
    situation: &Situation,
    config: &SimConfig,
    pitch: &Pitch,
) -> Vec3 {
    let r = config.agent_radius;
    let y = if player.torso.y < 0.0 {
        -(pitch.half_width + r)
    } else {
        pitch.half_width + r
    };
    let (lo, hi) = match player.side {
        Side::Left => (-pitch.half_length, -r),
        Side::Right => (r, pitch.half_length),
    };
    let start = player.torso.x.clamp(lo, hi);
    let free = |x: f64| {
        situation
            .players
            .iter()
            .all(|q| q.agent == player.agent || (q.torso.x - x).hypot(q.torso.y - y) >= 2.0 * r)
    };
    let attempts = config.max_num_safe_reposition_attempts.max(1) as i64;
    for k in 0..attempts {
        // 0, +1, -1, +2, -2, ... steps along the line, kept in the own half.
        let step = if k % 2 == 1 { (k + 1) / 2 } else { -(k / 2) };
        let x = start + step as f64 * 2.0 * r;
        if (lo..=hi).contains(&x) && free(x) {
            return Vec3::new(x, y, r);
        }
    }
    Vec3::new(start, y, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn player(id: u32, side: Side, unum: u32, x: f64, y: f64, z: f64) -> PlayerSnapshot {
        PlayerSnapshot::at_rest(id, side, unum, x, y, z)
    }

    fn run(
        fouls: &mut FoulReferee,
        situation: &Situation,
        cycles: u64,
        from: u64,
    ) -> Vec<(u64, FoulEvent)> {
        let config = SimConfig::default();
        let pitch = Pitch::new(&config);
        let mut found = Vec::new();
        for c in from..from + cycles {
            for f in fouls.analyse(situation, &config, &pitch, c, c as f64 * CYCLE, true) {
                found.push((c, f));
            }
        }
        found
    }

    #[test]
    fn a_fallen_field_player_is_incapable_after_fifteen_seconds_a_goalie_after_thirty() {
        let situation = Situation {
            players: vec![
                player(1, Side::Left, 2, -5.0, 0.0, 0.1),
                player(2, Side::Left, 1, -14.0, 0.0, 0.1),
            ],
            ..Situation::default()
        };
        let mut fouls = FoulReferee::default();
        let found = run(&mut fouls, &situation, 1600, 0);
        let first = |id| {
            found
                .iter()
                .find(|(_, f)| f.agent == AgentId(id))
                .map(|(c, _)| *c)
        };
        // 15 s = 750 cycles on the ground, counted from the first cycle.
        assert_eq!(first(1), Some(750));
        assert_eq!(first(2), Some(1500));
        assert!(found.iter().all(|(_, f)| f.kind == FoulKind::Incapable));
    }

    #[test]
    fn standing_up_in_time_forgets_the_fall() {
        let config = SimConfig::default();
        let pitch = Pitch::new(&config);
        let mut fouls = FoulReferee::default();
        let lying = Situation {
            players: vec![player(1, Side::Left, 2, -5.0, 0.0, 0.1)],
            ..Situation::default()
        };
        let standing = Situation {
            players: vec![player(1, Side::Left, 2, -5.0, 0.0, 0.35)],
            ..Situation::default()
        };
        let mut cycle = 0;
        for _ in 0..3 {
            for (situation, n) in [(&lying, 700), (&standing, 30)] {
                for _ in 0..n {
                    let found = fouls.analyse(situation, &config, &pitch, cycle, 0.0, true);
                    assert!(found.is_empty(), "foul at cycle {cycle}");
                    cycle += 1;
                }
            }
        }
    }

    #[test]
    fn the_fourth_defender_in_the_area_is_the_one_penalised() {
        let config = SimConfig::default();
        let pitch = Pitch::new(&config);
        let mut fouls = FoulReferee::default();
        let mut situation = Situation::default();
        for k in 0..4u32 {
            situation.players.push(player(
                k + 1,
                Side::Right,
                k + 1,
                14.0,
                -2.0 + k as f64,
                0.35,
            ));
            let found = fouls.analyse(&situation, &config, &pitch, k as u64, 0.0, true);
            if k < 3 {
                assert!(found.is_empty());
            } else {
                assert_eq!(
                    found,
                    vec![FoulEvent {
                        kind: FoulKind::IllegalDefence,
                        agent: AgentId(4)
                    }]
                );
            }
        }
        // Attackers in the same area do not count for the defenders.
        let mut attackers = FoulReferee::default();
        let situation = Situation {
            players: (1..=5)
                .map(|k| player(k, Side::Left, k, 14.0, 0.0, 0.35))
                .collect(),
            ..Situation::default()
        };
        assert!(run(&mut attackers, &situation, 3, 0).is_empty());
    }

    #[test]
    fn a_third_player_joining_a_touch_group_is_penalised_not_a_goalie_in_its_area() {
        let config = SimConfig::default();
        let pitch = Pitch::new(&config);
        let mut fouls = FoulReferee::default();
        let mut situation = Situation {
            players: vec![
                player(1, Side::Left, 2, 0.0, 0.0, 0.35),
                player(2, Side::Right, 3, 0.3, 0.0, 0.35),
                player(3, Side::Right, 4, 0.3, 0.3, 0.35),
            ],
            player_contacts: vec![(AgentId(1), AgentId(2))],
            ..Situation::default()
        };
        assert!(
            fouls
                .analyse(&situation, &config, &pitch, 0, 0.0, true)
                .is_empty()
        );
        situation.player_contacts.push((AgentId(2), AgentId(3)));
        let found = fouls.analyse(&situation, &config, &pitch, 1, 0.02, true);
        assert_eq!(
            found,
            vec![FoulEvent {
                kind: FoulKind::Touching,
                agent: AgentId(3)
            }]
        );
        assert_eq!(
            touch_groups(&situation),
            vec![vec![AgentId(1), AgentId(2), AgentId(3)]]
        );
        // The newest member is a goalie in its own area: the next newest goes.
        let mut fouls = FoulReferee::default();
        let mut situation = Situation {
            players: vec![
                player(1, Side::Left, 2, 14.0, 0.0, 0.35),
                player(2, Side::Left, 3, 14.3, 0.0, 0.35),
                player(3, Side::Right, 1, 14.3, 0.3, 0.35),
            ],
            player_contacts: vec![(AgentId(1), AgentId(2))],
            ..Situation::default()
        };
        fouls.analyse(&situation, &config, &pitch, 0, 0.0, true);
        situation.player_contacts.push((AgentId(2), AgentId(3)));
        let found = fouls.analyse(&situation, &config, &pitch, 1, 0.02, true);
        assert_eq!(found.len(), 1);
        assert_ne!(found[0].agent, AgentId(3));
    }

    #[test]
    fn running_into_a_standing_opponent_is_charging_going_for_the_ball_is_not() {
        let config = SimConfig::default();
        let pitch = Pitch::new(&config);
        let mut charger = player(1, Side::Left, 2, 0.0, 0.0, 0.35);
        charger.velocity = Vec3::new(0.6, 0.0, 0.0);
        let victim = player(2, Side::Right, 3, 0.3, 0.0, 0.35);
        let situation = Situation {
            ball: Vec3::new(5.0, 5.0, 0.042),
            players: vec![charger.clone(), victim.clone()],
            player_contacts: vec![(AgentId(1), AgentId(2))],
            ..Situation::default()
        };
        let mut fouls = FoulReferee::default();
        let mut found = Vec::new();
        for c in 0..20 {
            found.extend(fouls.analyse(&situation, &config, &pitch, c, c as f64 * CYCLE, true));
        }
        // Judged once, after 0.2 s of contact.
        assert_eq!(
            found,
            vec![FoulEvent {
                kind: FoulKind::Charging,
                agent: AgentId(1)
            }]
        );
        // The same run with the ball just behind the opponent: going for the ball.
        let near_ball = Situation {
            ball: Vec3::new(0.8, 0.05, 0.042),
            ..situation.clone()
        };
        let mut fouls = FoulReferee::default();
        for c in 0..20 {
            assert!(
                fouls
                    .analyse(&near_ball, &config, &pitch, c, c as f64 * CYCLE, true)
                    .is_empty()
            );
        }
        // Walking slowly into each other is no foul either.
        let mut slow = situation.clone();
        slow.players[0].velocity = Vec3::new(0.2, 0.0, 0.0);
        let mut fouls = FoulReferee::default();
        for c in 0..20 {
            assert!(
                fouls
                    .analyse(&slow, &config, &pitch, c, c as f64 * CYCLE, true)
                    .is_empty()
            );
        }
    }

    #[test]
    fn a_penalised_player_is_held_then_put_beside_the_field_at_a_free_spot() {
        let config = SimConfig::default();
        let pitch = Pitch::new(&config);
        let situation = Situation {
            players: vec![
                player(1, Side::Left, 2, -5.0, 9.0, 0.1),
                // Someone already stands where the first try would put it.
                player(2, Side::Left, 3, -5.1, 10.4, 0.35),
            ],
            ..Situation::default()
        };
        let mut fouls = FoulReferee::default();
        fouls.analyse(&situation, &config, &pitch, 0, 0.0, false);
        fouls.penalise(AgentId(1), &Vec3::new(-5.0, 9.0, 0.1), 1.0, 25);
        assert!(fouls.is_penalised(AgentId(1)));
        let mut orders = Vec::new();
        fouls.serve_penalties(&situation, &config, &pitch, 10, &mut orders);
        assert_eq!(
            orders,
            vec![Order::MovePlayer {
                agent: AgentId(1),
                torso: Vec3::new(-5.0, 9.0, 1.0)
            }]
        );
        orders.clear();
        fouls.serve_penalties(&situation, &config, &pitch, 25, &mut orders);
        assert_eq!(
            orders,
            vec![Order::Reposition {
                agent: AgentId(1),
                torso: Vec3::new(-4.2, 10.4, 0.4),
                yaw: 0.0
            }]
        );
        assert!(!fouls.is_penalised(AgentId(1)));
    }
}
