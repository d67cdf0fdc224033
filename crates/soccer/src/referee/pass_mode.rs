//! Pass mode (`pass_left`/`pass_right`, asked for with the `(pass)` effector): a team with the
//! ball at its feet and no opponent near may ask for a few seconds in which opponents keep
//! away; afterwards that team may not score until it has really played the ball (moved it away
//! and touched it with two players), for `PassModeScoreWaitTime`.

use physics::Vec3;

use super::clearing::clear_circle;
use super::situation::{Order, Situation};
use crate::config::SimConfig;
use crate::game::GameState;
use crate::ids::AgentId;
use protocol::{PlayMode, Side};

/// How far the ball must move from where the pass mode began before a goal may count (m).
const CLEAR_TO_SCORE_DISTANCE: f64 = 1.0;
/// How many different teammates must touch the ball before a goal may count.
const CLEAR_TO_SCORE_TOUCHERS: usize = 2;

/// A running pass mode.
#[derive(Clone, Debug, PartialEq)]
struct ActivePass {
    side: Side,
    started: f64,
    spot: Vec3,
}

/// The wait after a pass mode during which a goal needs the ball cleared to score.
#[derive(Clone, Debug, PartialEq)]
struct ScoreWait {
    until: f64,
    spot: Vec3,
    touchers: Vec<AgentId>,
    cleared: bool,
}

/// The pass-mode rules of both teams.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PassReferee {
    active: Option<ActivePass>,
    last_end: [Option<f64>; 2],
    score_wait: [Option<ScoreWait>; 2],
}

impl PassReferee {
    /// Whether a goal by `side` does not count (its score wait is on and the ball not cleared).
    pub fn blocks_goal(&self, side: Side) -> bool {
        self.score_wait[side.index()]
            .as_ref()
            .is_some_and(|w| !w.cleared)
    }

    /// After a goal: no wait carries over.
    pub fn reset_score_wait(&mut self, game: &mut GameState) {
        self.score_wait = [None, None];
        self.active = None;
        game.pass_mode_score_wait = [None, None];
    }

    /// Grants requests, runs the active pass mode and the score waits.
    pub fn update(
        &mut self,
        game: &mut GameState,
        situation: &Situation,
        config: &SimConfig,
        orders: &mut Vec<Order>,
    ) {
        let now = game.game_time;
        for &agent in &situation.pass_requests {
            if game.play_mode == PlayMode::PlayOn
                && let Some(side) = self.grants(agent, game, situation, config)
            {
                tracing::info!(agent = agent.0, team = side.percept_name(), "pass mode");
                game.set_play_mode(match side {
                    Side::Left => PlayMode::PassLeft,
                    Side::Right => PlayMode::PassRight,
                });
                self.active = Some(ActivePass {
                    side,
                    started: now,
                    spot: situation.ball,
                });
            }
        }
        self.run_active(game, situation, config, orders);
        for side in [Side::Left, Side::Right] {
            let wait = &mut self.score_wait[side.index()];
            if wait.as_ref().is_some_and(|w| now >= w.until) {
                *wait = None;
            }
            if let Some(w) = wait.as_mut() {
                for toucher in &situation.ball_touchers {
                    let mate = situation.player(*toucher).is_some_and(|p| p.side == side);
                    if mate && !w.touchers.contains(toucher) {
                        w.touchers.push(*toucher);
                    }
                }
                let moved = (situation.ball - w.spot).xy().norm() >= CLEAR_TO_SCORE_DISTANCE;
                w.cleared |= moved && w.touchers.len() >= CLEAR_TO_SCORE_TOUCHERS;
            }
            game.pass_mode_score_wait[side.index()] =
                wait.as_ref().filter(|w| !w.cleared).map(|w| w.until - now);
        }
    }

    /// The team of `agent` if its request is granted: the ball (nearly) still and close to
    /// the agent, no opponent near it, and the team's last pass mode long enough ago.
    fn grants(
        &self,
        agent: AgentId,
        game: &GameState,
        situation: &Situation,
        config: &SimConfig,
    ) -> Option<Side> {
        let p = situation.player(agent)?;
        let ball = situation.ball;
        let flat = |v: Vec3| v.xy().norm();
        let still = situation.ball_velocity.norm() <= config.pass_mode_max_ball_speed;
        let close = flat(p.torso - ball) <= config.pass_mode_max_ball_dist;
        let free = situation
            .players
            .iter()
            .filter(|q| q.side != p.side)
            .all(|q| flat(q.torso - ball) >= config.pass_mode_min_opp_ball_dist);
        let rested = self.last_end[p.side.index()]
            .is_none_or(|t| game.game_time - t >= config.pass_mode_retry_wait_time);
        if !(still && close && free && rested) {
            tracing::debug!(
                agent = agent.0,
                still,
                close,
                free,
                rested,
                "pass mode refused"
            );
            return None;
        }
        Some(p.side)
    }

    fn run_active(
        &mut self,
        game: &mut GameState,
        situation: &Situation,
        config: &SimConfig,
        orders: &mut Vec<Order>,
    ) {
        let Some(active) = self.active.clone() else {
            return;
        };
        let mode = match active.side {
            Side::Left => PlayMode::PassLeft,
            Side::Right => PlayMode::PassRight,
        };
        if game.play_mode != mode {
            self.active = None;
            return;
        }
        let min = config.pass_mode_min_opp_ball_dist;
        clear_circle(
            &situation.players,
            active.side.opponent(),
            &situation.ball,
            min,
            min,
            orders,
        );
        let kicked = situation.ball_velocity.norm() > config.pass_mode_max_ball_speed;
        let over = game.game_time - active.started >= config.pass_mode_duration;
        if kicked || over {
            game.set_play_mode(PlayMode::PlayOn);
            self.active = None;
            self.last_end[active.side.index()] = Some(game.game_time);
            self.score_wait[active.side.index()] = Some(ScoreWait {
                until: game.game_time + config.pass_mode_score_wait_time,
                spot: active.spot,
                touchers: Vec::new(),
                cleared: false,
            });
        }
    }
}
