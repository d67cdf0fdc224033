//! The referee (`SoccerRuleAspect`, `BallStateAspect`): play-mode transitions, goals, the ball
//! out of play, set pieces, drop balls, halves, the automatic referee's fouls and pass mode.
//!
//! [`Referee::update`] runs once per cycle after the physics step. It reads a [`Situation`]
//! (ball, players, contacts) and the [`GameState`], changes the game state, and returns
//! [`Order`]s (place the ball, move a player) that the simulation carries out; it never touches
//! the physics world itself.

pub mod clearing;
pub mod fouls;
pub(crate) mod join;
pub(crate) mod observe;
pub(crate) mod orders;
pub mod pass_mode;
mod penalty_shootout;
pub mod pitch;
pub mod situation;

use physics::Vec3;

use crate::CYCLE;
use crate::config::SimConfig;
use crate::game::{FoulKind, GameState};
use crate::ids::AgentId;
use protocol::{PlayMode, Side};

use clearing::{clear_area, clear_circle};
use fouls::FoulReferee;
use pass_mode::PassReferee;
use pitch::Pitch;
pub use situation::{Order, PlayerSnapshot, Situation};

/// A set piece's touch only counts this long after the pause ends (s): the original compares
/// the touch time with the mode change plus the pause plus this margin.
const TOUCH_MARGIN: f64 = 0.03;
/// Seconds after GameOver before an automatic quit.
const QUIT_DELAY: f64 = 10.0;
/// Clocks add 0.02 s per cycle in floating point: durations are compared with this slack so
/// that 50 cycles make a second.
const TIME_SLACK: f64 = 1e-6;

/// Whether `elapsed` seconds have reached `duration`.
fn reached(elapsed: f64, duration: f64) -> bool {
    elapsed >= duration - TIME_SLACK
}

/// The last agent that touched the ball.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Touch {
    /// Who.
    pub agent: AgentId,
    /// Its team.
    pub side: Side,
    /// Game time of the touch (s).
    pub time: f64,
}

/// The kicker of a kick-off or set piece, watched for a second touch before anybody else's.
#[derive(Copy, Clone, Debug, PartialEq)]
struct TakerWatch {
    agent: AgentId,
    side: Side,
    /// The kicker's first contact has ended.
    released: bool,
    kick_off: bool,
}

/// A team that may not score straight from its kick (an indirect free kick or a kick-off).
#[derive(Copy, Clone, Debug, PartialEq)]
struct NoDirectGoal {
    side: Side,
    taker: AgentId,
    kick_off: bool,
}

/// The referee's memory between cycles.
#[derive(Clone, Debug)]
pub struct Referee {
    pitch: Pitch,
    /// The play mode as the referee last saw it (a different one was set from outside).
    mode_seen: PlayMode,
    /// Where the current set piece is taken.
    spot: Vec3,
    last_touch: Option<Touch>,
    last_in_field: Vec3,
    taker: Option<TakerWatch>,
    no_direct_goal: Option<NoDirectGoal>,
    fouls: FoulReferee,
    pass: PassReferee,
    /// Seconds spent in GameOver (the clock stands then).
    game_over_for: f64,
    /// `PenaltyShootout` still in force: it ends with the first goal.
    penalty_shootout: bool,
}

impl Referee {
    /// A referee for a game on `config`'s field.
    pub fn new(config: &SimConfig) -> Referee {
        let pitch = Pitch::new(config);
        if config.change_sides_in_second_half {
            tracing::warn!("ChangeSidesInSecondHalf is not supported: teams keep their sides");
        }
        if config.use_offside {
            tracing::warn!("UseOffside is not refereed: offside is never called");
        }
        Referee {
            pitch,
            mode_seen: PlayMode::BeforeKickOff,
            spot: pitch.centre_spot(),
            last_touch: None,
            last_in_field: pitch.centre_spot(),
            taker: None,
            no_direct_goal: None,
            fouls: FoulReferee::default(),
            pass: PassReferee::default(),
            game_over_for: 0.0,
            penalty_shootout: config.penalty_shootout,
        }
    }

    /// Whether the penalty shootout rules are in force (`PenaltyShootout`, until the first goal).
    pub fn penalty_shootout(&self) -> bool {
        self.penalty_shootout
    }

    /// The last agent that touched the ball.
    pub fn last_touch(&self) -> Option<Touch> {
        self.last_touch
    }

    /// Where the current set piece is taken.
    pub fn set_piece_spot(&self) -> Vec3 {
        self.spot
    }

    /// The foul bookkeeping.
    pub fn fouls(&self) -> &FoulReferee {
        &self.fouls
    }

    /// Whether fouls are judged in `mode` (not while the game is paused).
    pub fn judges_fouls(mode: PlayMode) -> bool {
        !matches!(
            mode,
            PlayMode::BeforeKickOff | PlayMode::GameOver | PlayMode::GoalLeft | PlayMode::GoalRight
        )
    }

    /// Whether the game should end now (`AutomaticQuit`, 10 s after GameOver).
    pub fn quit_due(&self, config: &SimConfig) -> bool {
        config.automatic_quit && reached(self.game_over_for, QUIT_DELAY)
    }

    /// One cycle of refereeing, after the physics step and the clock's advance.
    pub fn update(
        &mut self,
        game: &mut GameState,
        situation: &Situation,
        config: &SimConfig,
        cycle: u64,
    ) -> Vec<Order> {
        let mut orders = Vec::new();
        if game.play_mode != self.mode_seen {
            self.mode_set_from_outside(game, situation);
        }
        if self.penalty_shootout && game.play_mode == PlayMode::GoalLeft {
            self.penalty_shootout = false;
        }
        self.record_touches(game, situation);
        if self.pitch.ball_on_field(&situation.ball) {
            self.last_in_field = situation.ball;
        }
        let paused = !Self::judges_fouls(game.play_mode);
        let found = self.fouls.analyse(
            situation,
            config,
            &self.pitch,
            cycle,
            game.game_time,
            !paused,
        );
        for foul in found {
            self.punish(game, situation, config, cycle, &foul, &mut orders);
        }
        self.fouls
            .serve_penalties(situation, config, &self.pitch, cycle, &mut orders);
        self.pass.update(game, situation, config, &mut orders);
        if self.penalty_shootout && !paused {
            self.keep_the_goalie_in_its_area(game, situation);
        }
        match game.play_mode {
            PlayMode::BeforeKickOff => self.before_kick_off(game, situation, config, &mut orders),
            PlayMode::KickOffLeft | PlayMode::KickOffRight => {
                self.kick_off(game, situation, config, &mut orders)
            }
            PlayMode::PlayOn | PlayMode::PassLeft | PlayMode::PassRight => {
                self.play_on(game, situation, &mut orders)
            }
            PlayMode::KickInLeft
            | PlayMode::KickInRight
            | PlayMode::CornerKickLeft
            | PlayMode::CornerKickRight
            | PlayMode::FreeKickLeft
            | PlayMode::FreeKickRight
            | PlayMode::DirectFreeKickLeft
            | PlayMode::DirectFreeKickRight
            | PlayMode::OffsideLeft
            | PlayMode::OffsideRight => self.set_piece(game, situation, config, &mut orders),
            PlayMode::GoalKickLeft | PlayMode::GoalKickRight => {
                self.goal_kick(game, situation, config, &mut orders)
            }
            PlayMode::GoalLeft | PlayMode::GoalRight => {
                self.after_goal(game, situation, config, &mut orders)
            }
            PlayMode::GameOver => {}
        }
        self.check_time(game, config);
        self.mode_seen = game.play_mode;
        orders
    }

    /// A trainer changed the play mode: the set piece is taken where the ball is, nobody is
    /// watched for a double touch.
    fn mode_set_from_outside(&mut self, game: &GameState, situation: &Situation) {
        self.spot = self.pitch.free_kick_spot(&situation.ball);
        self.taker = None;
        if game.play_mode != PlayMode::PlayOn {
            self.no_direct_goal = None;
        }
    }

    fn record_touches(&mut self, game: &GameState, situation: &Situation) {
        if let Some(&agent) = situation.ball_touchers.first()
            && let Some(p) = situation.player(agent)
        {
            self.last_touch = Some(Touch {
                agent,
                side: p.side,
                time: game.game_time,
            });
        }
    }

    /// Starts a set piece for `mode` at `spot`: the ball is put there at once.
    fn start_set_piece(
        &mut self,
        game: &mut GameState,
        mode: PlayMode,
        spot: Vec3,
        orders: &mut Vec<Order>,
    ) {
        self.spot = spot;
        self.taker = None;
        self.no_direct_goal = None;
        game.set_play_mode(mode);
        orders.push(Order::PlaceBall(spot));
    }

    /// A touch of the ball by a player after the current mode (plus `pause`) began.
    fn touched_since(&self, game: &GameState, pause: f64) -> Option<Touch> {
        self.last_touch
            .filter(|t| t.time > game.mode_changed_at + pause - 1e-9)
    }

    fn before_kick_off(
        &mut self,
        game: &mut GameState,
        situation: &Situation,
        config: &SimConfig,
        orders: &mut Vec<Order>,
    ) {
        if situation.players.is_empty() {
            return;
        }
        game.lead_time += CYCLE;
        if !config.start_any_field_position {
            self.clear_from_opponent_halves(situation, orders);
        }
        if config.automatic_kick_off && reached(game.lead_time, config.wait_before_kick_off) {
            game.kick_off(None);
        }
    }

    /// Every player out of the opponents' half.
    fn clear_from_opponent_halves(&self, situation: &Situation, orders: &mut Vec<Order>) {
        for side in [Side::Left, Side::Right] {
            let half = self.pitch.own_half(side.opponent());
            clear_area(
                &situation.players,
                side,
                &half,
                self.pitch.free_kick_move_dist,
                orders,
            );
        }
    }

    fn kick_off(
        &mut self,
        game: &mut GameState,
        situation: &Situation,
        config: &SimConfig,
        orders: &mut Vec<Order>,
    ) {
        let kicker = if game.play_mode == PlayMode::KickOffLeft {
            Side::Left
        } else {
            Side::Right
        };
        // The defenders stay in their half and out of the centre circle until the kick.
        let defenders = kicker.opponent();
        clear_area(
            &situation.players,
            defenders,
            &self.pitch.own_half(kicker),
            self.pitch.free_kick_move_dist,
            orders,
        );
        clear_circle(
            &situation.players,
            defenders,
            &self.pitch.centre_spot(),
            self.pitch.free_kick_distance,
            self.pitch.free_kick_move_dist,
            orders,
        );
        if let Some(touch) = self.touched_since(game, 0.0) {
            game.set_play_mode(PlayMode::PlayOn);
            if situation.players.len() > 2 && !self.penalty_shootout {
                self.taker = Some(TakerWatch {
                    agent: touch.agent,
                    side: touch.side,
                    released: false,
                    kick_off: true,
                });
                if touch.side == kicker {
                    self.no_direct_goal = Some(NoDirectGoal {
                        side: kicker,
                        taker: touch.agent,
                        kick_off: true,
                    });
                }
            }
        } else if game.mode_time() > config.rule_drop_ball_time + TIME_SLACK {
            self.drop_ball(game, situation, orders);
        }
    }

    fn play_on(&mut self, game: &mut GameState, situation: &Situation, orders: &mut Vec<Order>) {
        // The goal is judged on the checks as they stood before this cycle's touches.
        if self.check_goal(game, situation, orders) {
            return;
        }
        self.update_kick_checks(situation);
        if !self.pitch.ball_on_field(&situation.ball) {
            self.ball_out(game, situation, orders);
        } else if let Some(foul) = self.double_touch(situation) {
            if foul.kick_off {
                let unum = situation.player(foul.agent).map_or(0, |p| p.unum);
                game.record_foul(FoulKind::KickOff, foul.side, unum);
            }
            let spot = self.pitch.free_kick_spot(&situation.ball);
            let mode = free_kick_mode(foul.side.opponent(), false);
            self.start_set_piece(game, mode, spot, orders);
        }
    }

    /// The watched kicker touched the ball again before anybody else did.
    fn double_touch(&mut self, situation: &Situation) -> Option<TakerWatch> {
        let watch = self.taker?;
        let touching = situation.ball_touchers.contains(&watch.agent);
        if touching && watch.released {
            self.taker = None;
            return Some(watch);
        }
        None
    }

    /// Forgets the kick checks once someone else touched the ball (or, after a kick-off, the
    /// ball left the centre circle).
    fn update_kick_checks(&mut self, situation: &Situation) {
        if let Some(watch) = self.taker.as_mut() {
            if situation.ball_touchers.iter().any(|a| *a != watch.agent) {
                self.taker = None;
            } else if !situation.ball_touchers.contains(&watch.agent) {
                watch.released = true;
            }
        }
        if let Some(block) = self.no_direct_goal {
            let other_touched = situation.ball_touchers.iter().any(|a| *a != block.taker);
            let left_circle = block.kick_off
                && situation.ball.x.hypot(situation.ball.y) > self.pitch.free_kick_distance;
            if other_touched || left_circle {
                self.no_direct_goal = None;
            }
        }
    }

    /// Scores a goal, or punishes one that may not count with a goal kick. Returns whether the
    /// ball was in a goal.
    fn check_goal(
        &mut self,
        game: &mut GameState,
        situation: &Situation,
        orders: &mut Vec<Order>,
    ) -> bool {
        let Some(scorer) = self
            .pitch
            .scoring_team(&situation.ball, &situation.ball_velocity)
        else {
            return false;
        };
        // A penalty may be scored straight from the kick.
        let blocked = (!self.penalty_shootout
            && self.no_direct_goal.is_some_and(|b| b.side == scorer))
            || self.pass.blocks_goal(scorer);
        if blocked {
            tracing::info!(team = scorer.percept_name(), "goal not allowed: goal kick");
            let defenders = scorer.opponent();
            let spot = self.pitch.goal_kick_spot(defenders);
            self.start_set_piece(game, goal_kick_mode(defenders), spot, orders);
        } else {
            self.score_goal(game, scorer);
        }
        true
    }

    /// `scorer` scores: the score, no kick watched any more, no pass-mode wait carried over, and
    /// Goal_Left/Right.
    fn score_goal(&mut self, game: &mut GameState, scorer: Side) {
        game.score[scorer.index()] += 1;
        tracing::info!(
            team = scorer.percept_name(),
            left = game.score[0],
            right = game.score[1],
            "goal"
        );
        self.taker = None;
        self.no_direct_goal = None;
        self.pass.reset_score_wait(game);
        let mode = match scorer {
            Side::Left => PlayMode::GoalLeft,
            Side::Right => PlayMode::GoalRight,
        };
        game.set_play_mode(mode);
    }

    /// Penalty shootout: a goalie out of its area concedes the goal, which ends the shootout.
    fn keep_the_goalie_in_its_area(&mut self, game: &mut GameState, situation: &Situation) {
        if penalty_shootout::goalie_left_its_area(&self.pitch, situation) {
            tracing::info!(
                "penalty shootout: the goalie left its penalty area, goal for the left team"
            );
            self.penalty_shootout = false;
            self.score_goal(game, Side::Left);
        }
    }

    /// The ball left the field: kick-in, corner or goal kick against the last toucher's team.
    fn ball_out(&mut self, game: &mut GameState, situation: &Situation, orders: &mut Vec<Order>) {
        let Some(touch) = self.last_touch else {
            return;
        };
        let ball = situation.ball;
        let awarded = touch.side.opponent();
        if self.pitch.over_goal_line(&ball) {
            let goal_owner = if ball.x > 0.0 {
                Side::Right
            } else {
                Side::Left
            };
            if touch.side == goal_owner {
                let spot = self.pitch.corner_spot(awarded, &ball);
                self.start_set_piece(game, corner_mode(awarded), spot, orders);
            } else {
                let spot = self.pitch.goal_kick_spot(goal_owner);
                self.start_set_piece(game, goal_kick_mode(goal_owner), spot, orders);
            }
        } else {
            let spot = self.pitch.kick_in_spot(&self.last_in_field);
            self.start_set_piece(game, kick_in_mode(awarded), spot, orders);
        }
    }

    /// Kick-in, corner, free kicks (and offside, a free kick): a pause, then the opponents keep
    /// their distance and the ball waits at the spot until the taking team plays it.
    fn set_piece(
        &mut self,
        game: &mut GameState,
        situation: &Situation,
        config: &SimConfig,
        orders: &mut Vec<Order>,
    ) {
        let (team, indirect) = set_piece_team(game.play_mode);
        let pause = config.rule_kick_in_pause_time;
        if !reached(game.mode_time(), pause) {
            return;
        }
        clear_circle(
            &situation.players,
            team.opponent(),
            &self.spot,
            self.pitch.free_kick_distance,
            self.pitch.free_kick_move_dist,
            orders,
        );
        if let Some(touch) = self.touched_since(game, pause + TOUCH_MARGIN) {
            self.kick_taken(game, touch, indirect);
        } else if game.mode_time() > config.rule_drop_ball_time + TIME_SLACK {
            self.drop_ball(game, situation, orders);
        } else {
            orders.push(Order::PlaceBall(self.spot));
        }
    }

    /// A goal kick: the opponents leave the penalty area; play goes on once the ball has left
    /// it.
    fn goal_kick(
        &mut self,
        game: &mut GameState,
        situation: &Situation,
        config: &SimConfig,
        orders: &mut Vec<Order>,
    ) {
        let team = if game.play_mode == PlayMode::GoalKickLeft {
            Side::Left
        } else {
            Side::Right
        };
        let pause = config.rule_kick_in_pause_time;
        if !reached(game.mode_time(), pause) {
            return;
        }
        let area = self.pitch.penalty_area(team);
        clear_area(
            &situation.players,
            team.opponent(),
            &area,
            self.pitch.free_kick_move_dist,
            orders,
        );
        let touch = self.touched_since(game, pause + TOUCH_MARGIN);
        if !area.contains(&situation.ball) {
            match touch {
                Some(touch) => self.kick_taken(game, touch, false),
                None => game.set_play_mode(PlayMode::PlayOn),
            }
        } else if game.mode_time() > config.rule_drop_ball_time + TIME_SLACK {
            self.drop_ball(game, situation, orders);
        } else if touch.is_none() {
            orders.push(Order::PlaceBall(self.spot));
        }
    }

    /// The set piece was taken by `touch`: play on, the kicker watched for a double touch.
    fn kick_taken(&mut self, game: &mut GameState, touch: Touch, indirect: bool) {
        game.set_play_mode(PlayMode::PlayOn);
        self.taker = Some(TakerWatch {
            agent: touch.agent,
            side: touch.side,
            released: false,
            kick_off: false,
        });
        self.no_direct_goal = indirect.then_some(NoDirectGoal {
            side: touch.side,
            taker: touch.agent,
            kick_off: false,
        });
    }

    /// Goal_Left/Right: the teams go back to their halves; after `RuleGoalPauseTime` the ball
    /// is at the centre and the team that conceded kicks off.
    fn after_goal(
        &mut self,
        game: &mut GameState,
        situation: &Situation,
        config: &SimConfig,
        orders: &mut Vec<Order>,
    ) {
        let conceded = if game.play_mode == PlayMode::GoalLeft {
            Side::Right
        } else {
            Side::Left
        };
        clear_area(
            &situation.players,
            conceded,
            &self.pitch.own_half(conceded.opponent()),
            self.pitch.free_kick_move_dist,
            orders,
        );
        if reached(game.mode_time(), config.rule_goal_pause_time) {
            orders.push(Order::PlaceBall(self.pitch.centre_spot()));
            self.last_touch = None;
            game.kick_off(Some(conceded));
        }
    }

    /// Drops the ball where it is (out of the penalty areas), clears both teams from it and
    /// plays on.
    pub fn drop_ball(
        &mut self,
        game: &mut GameState,
        situation: &Situation,
        orders: &mut Vec<Order>,
    ) {
        let spot = self.pitch.drop_ball_spot(&situation.ball);
        orders.push(Order::PlaceBall(spot));
        for side in [Side::Left, Side::Right] {
            clear_circle(
                &situation.players,
                side,
                &spot,
                self.pitch.free_kick_distance,
                self.pitch.free_kick_move_dist,
                orders,
            );
        }
        self.taker = None;
        self.no_direct_goal = None;
        self.spot = spot;
        game.set_play_mode(PlayMode::PlayOn);
        // Also called outside `update` (the trainer's `dropBall`): this change is the referee's.
        self.mode_seen = PlayMode::PlayOn;
    }

    /// Records a foul and starts the offender's penalty: held in the air, then put beside the
    /// field; for a self-collision its parts' joints are frozen instead.
    fn punish(
        &mut self,
        game: &mut GameState,
        situation: &Situation,
        config: &SimConfig,
        cycle: u64,
        foul: &fouls::FoulEvent,
        orders: &mut Vec<Order>,
    ) {
        let Some(p) = situation.player(foul.agent) else {
            return;
        };
        game.record_foul(foul.kind, p.side, p.unum);
        if foul.kind == FoulKind::SelfCollision {
            let joints = situation
                .self_collisions
                .iter()
                .find(|(a, _)| *a == foul.agent)
                .map(|(_, j)| j.clone())
                .unwrap_or_default();
            let frozen_cycles = (config.self_collision_joint_frozen_time / CYCLE).round() as u64;
            let thaw_cycles = (config.self_collision_joint_thaw_time / CYCLE).round() as u64;
            self.fouls
                .freeze(foul.agent, cycle + frozen_cycles + thaw_cycles);
            orders.push(Order::FreezeJoints {
                agent: foul.agent,
                joints,
                frozen_cycles,
                thaw_cycles,
            });
            return;
        }
        let held = situation
            .players
            .iter()
            .filter(|q| self.fouls.is_penalised(q.agent))
            .count();
        let height = 1.0 + 0.01 * held as f64;
        let hold = (config.foul_hold_time / CYCLE).round() as u64;
        self.fouls
            .penalise(foul.agent, &p.torso, height, cycle + hold);
    }

    /// Half time and the end of the game.
    fn check_time(&mut self, game: &mut GameState, config: &SimConfig) {
        let half = config.rule_half_time;
        if game.play_mode == PlayMode::GameOver {
            self.game_over_for += CYCLE;
            return;
        }
        if game.half == 1 && reached(game.game_time, half) {
            if config.single_half_time {
                game.set_play_mode(PlayMode::GameOver);
            } else {
                game.half = 2;
                game.lead_time = 0.0;
                game.set_play_mode(PlayMode::BeforeKickOff);
            }
        } else if game.half == 2 && reached(game.game_time, 2.0 * half) {
            game.set_play_mode(PlayMode::GameOver);
        }
    }
}

fn free_kick_mode(team: Side, direct: bool) -> PlayMode {
    match (team, direct) {
        (Side::Left, false) => PlayMode::FreeKickLeft,
        (Side::Right, false) => PlayMode::FreeKickRight,
        (Side::Left, true) => PlayMode::DirectFreeKickLeft,
        (Side::Right, true) => PlayMode::DirectFreeKickRight,
    }
}

fn goal_kick_mode(team: Side) -> PlayMode {
    match team {
        Side::Left => PlayMode::GoalKickLeft,
        Side::Right => PlayMode::GoalKickRight,
    }
}

fn corner_mode(team: Side) -> PlayMode {
    match team {
        Side::Left => PlayMode::CornerKickLeft,
        Side::Right => PlayMode::CornerKickRight,
    }
}

fn kick_in_mode(team: Side) -> PlayMode {
    match team {
        Side::Left => PlayMode::KickInLeft,
        Side::Right => PlayMode::KickInRight,
    }
}

/// The team taking a set piece, and whether a goal straight from it is not allowed (kick-ins,
/// indirect free kicks, offside free kicks).
fn set_piece_team(mode: PlayMode) -> (Side, bool) {
    use PlayMode::*;
    match mode {
        KickInLeft => (Side::Left, true),
        KickInRight => (Side::Right, true),
        FreeKickLeft | OffsideRight => (Side::Left, true),
        FreeKickRight | OffsideLeft => (Side::Right, true),
        CornerKickLeft | DirectFreeKickLeft => (Side::Left, false),
        CornerKickRight | DirectFreeKickRight => (Side::Right, false),
        _ => (Side::Left, false),
    }
}

#[cfg(test)]
mod tests;
