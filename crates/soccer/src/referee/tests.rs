//! The play-mode rules, each with a hand-built situation.

use physics::Vec3;

use super::*;

const R: f64 = 0.042;

fn player(id: u32, side: Side, x: f64, y: f64) -> PlayerSnapshot {
    PlayerSnapshot::standing(id, side, x, y)
}

/// A game between agent 1 (left, at x -3) and agent 2 (right, at x 3), three players in all
/// (agent 3, left, far away) so that the kick-off rules for more than two agents apply.
struct Game {
    referee: Referee,
    game: GameState,
    config: SimConfig,
    situation: Situation,
    cycle: u64,
}

impl Game {
    fn new(mode: PlayMode) -> Game {
        let config = SimConfig::default();
        let mut game = GameState::default();
        let mut referee = Referee::new(&config);
        game.set_play_mode(mode);
        referee.mode_seen = mode;
        Game {
            referee,
            game,
            config,
            situation: Situation {
                ball: Vec3::new(0.0, 0.0, R),
                players: vec![
                    player(1, Side::Left, -3.0, 0.0),
                    player(2, Side::Right, 3.0, 0.0),
                    player(3, Side::Left, -10.0, 5.0),
                ],
                ..Situation::default()
            },
            cycle: 0,
        }
    }

    /// One cycle as the simulation runs it: the clock, then the referee.
    fn step(&mut self) -> Vec<Order> {
        self.game.advance_clock(CYCLE);
        self.cycle += 1;
        let orders = self
            .referee
            .update(&mut self.game, &self.situation, &self.config, self.cycle);
        self.situation.ball_touchers.clear();
        self.situation.pass_requests.clear();
        orders
    }

    fn steps(&mut self, n: usize) -> Vec<Order> {
        (0..n).flat_map(|_| self.step()).collect()
    }

    fn touch(&mut self, agent: u32) -> Vec<Order> {
        self.situation.ball_touchers = vec![AgentId(agent)];
        self.step()
    }

    fn ball(&mut self, x: f64, y: f64, z: f64) {
        self.situation.ball = Vec3::new(x, y, z);
    }

    fn mode(&self) -> PlayMode {
        self.game.play_mode
    }
}

fn placed_ball(orders: &[Order]) -> Option<Vec3> {
    orders.iter().rev().find_map(|o| match o {
        Order::PlaceBall(p) => Some(*p),
        _ => None,
    })
}

fn moved(orders: &[Order], agent: u32) -> Option<Vec3> {
    orders.iter().rev().find_map(|o| match o {
        Order::MovePlayer { agent: a, torso }
        | Order::Reposition {
            agent: a, torso, ..
        } if *a == AgentId(agent) => Some(*torso),
        _ => None,
    })
}

#[test]
fn a_kick_off_turns_into_play_on_at_the_first_touch() {
    let mut g = Game::new(PlayMode::KickOffLeft);
    g.steps(10);
    assert_eq!(g.mode(), PlayMode::KickOffLeft);
    g.touch(1);
    assert_eq!(g.mode(), PlayMode::PlayOn);
}

#[test]
fn at_kick_off_the_defenders_keep_out_of_the_circle_and_the_other_half() {
    let mut g = Game::new(PlayMode::KickOffLeft);
    g.situation.players[1].torso = Vec3::new(1.0, 0.5, 0.35);
    g.situation.players.push(player(4, Side::Right, -1.0, 4.0));
    let orders = g.step();
    let to = moved(&orders, 2).expect("the defender in the circle moves");
    assert!((to.xy().norm() - 2.5).abs() < 1e-9);
    assert!(
        moved(&orders, 4)
            .expect("the defender in the kicker's half moves")
            .x
            > 0.0
    );
    assert_eq!(
        moved(&orders, 1),
        None,
        "the kicking team may stand anywhere"
    );
}

#[test]
fn an_untouched_kick_off_is_a_dropped_ball_after_fifteen_seconds() {
    let mut g = Game::new(PlayMode::KickOffRight);
    g.steps(750);
    assert_eq!(g.mode(), PlayMode::KickOffRight);
    let orders = g.step();
    assert_eq!(g.mode(), PlayMode::PlayOn);
    assert_eq!(placed_ball(&orders), Some(Vec3::new(0.0, 0.0, R)));
}

#[test]
fn the_kick_off_team_cannot_score_straight_from_the_kick_off() {
    let mut g = Game::new(PlayMode::KickOffLeft);
    g.touch(1);
    // The ball flies from the centre straight into the right goal: no other touch, and it
    // never left the centre circle while a referee looked (one cycle jump).
    g.ball(15.3, 0.0, 0.2);
    let orders = g.step();
    assert_eq!(g.mode(), PlayMode::GoalKickRight);
    assert_eq!(g.game.score, [0, 0]);
    assert_eq!(placed_ball(&orders), Some(Vec3::new(14.0, 0.0, R)));
}

#[test]
fn once_the_ball_left_the_circle_the_kick_off_team_may_score() {
    let mut g = Game::new(PlayMode::KickOffLeft);
    g.touch(1);
    g.ball(5.0, 0.0, R);
    g.step();
    g.ball(15.3, 0.0, 0.2);
    g.step();
    assert_eq!(g.mode(), PlayMode::GoalLeft);
    assert_eq!(g.game.score, [1, 0]);
}

#[test]
fn a_goal_pauses_then_the_team_that_conceded_kicks_off_from_the_centre() {
    let mut g = Game::new(PlayMode::PlayOn);
    g.situation.ball_velocity = Vec3::new(-3.0, 0.0, 0.0);
    g.ball(-15.2, 0.4, R);
    g.step();
    assert_eq!(g.mode(), PlayMode::GoalRight);
    assert_eq!(g.game.score, [0, 1]);
    // The ball stays in the goal; no second goal is counted while the play is paused.
    let orders = g.steps(149);
    assert_eq!(g.mode(), PlayMode::GoalRight);
    assert_eq!(placed_ball(&orders), None);
    assert_eq!(g.game.score, [0, 1]);
    let orders = g.step();
    assert_eq!(g.mode(), PlayMode::KickOffLeft);
    assert_eq!(placed_ball(&orders), Some(Vec3::new(0.0, 0.0, R)));
}

#[test]
fn a_fast_ball_past_the_net_still_scores_if_it_came_between_the_posts() {
    let mut g = Game::new(PlayMode::PlayOn);
    g.situation.ball_velocity = Vec3::new(25.0, 1.0, 0.0);
    g.ball(15.7, 0.2, 0.1);
    g.step();
    assert_eq!(g.mode(), PlayMode::GoalLeft);
    // Beside the post, out over the goal line instead.
    let mut g = Game::new(PlayMode::PlayOn);
    g.touch(1);
    g.situation.ball_velocity = Vec3::new(1.0, 0.0, 0.0);
    g.ball(15.1, 2.0, R);
    g.step();
    assert_eq!(g.mode(), PlayMode::GoalKickRight);
}

#[test]
fn over_the_side_line_the_opponents_of_the_last_toucher_kick_in_where_it_went_out() {
    let mut g = Game::new(PlayMode::PlayOn);
    g.ball(4.0, 9.9, R);
    g.touch(2);
    g.ball(4.3, 10.1, R);
    let orders = g.step();
    assert_eq!(g.mode(), PlayMode::KickInLeft);
    assert_eq!(placed_ball(&orders), Some(Vec3::new(4.0, 10.0 - R, R)));
}

#[test]
fn over_the_goal_line_a_defenders_touch_gives_a_corner_an_attackers_a_goal_kick() {
    let mut g = Game::new(PlayMode::PlayOn);
    g.touch(2); // right defends the +x goal
    g.ball(15.2, -4.0, R);
    let orders = g.step();
    assert_eq!(g.mode(), PlayMode::CornerKickLeft);
    assert_eq!(
        placed_ball(&orders),
        Some(Vec3::new(15.0 - R, -(5.525 - R), R))
    );
    let mut g = Game::new(PlayMode::PlayOn);
    g.touch(1);
    g.ball(15.2, -4.0, R);
    let orders = g.step();
    assert_eq!(g.mode(), PlayMode::GoalKickRight);
    assert_eq!(placed_ball(&orders), Some(Vec3::new(14.0, 0.0, R)));
}

#[test]
fn nothing_happens_when_nobody_touched_the_ball_before_it_went_out() {
    let mut g = Game::new(PlayMode::PlayOn);
    g.ball(0.0, 11.0, R);
    g.steps(5);
    assert_eq!(g.mode(), PlayMode::PlayOn);
}

#[test]
fn a_kick_in_waits_a_second_then_holds_the_ball_and_clears_the_opponents() {
    let mut g = Game::new(PlayMode::PlayOn);
    g.ball(4.0, 9.9, R);
    g.touch(2);
    g.ball(4.3, 10.1, R);
    g.step();
    assert_eq!(g.mode(), PlayMode::KickInLeft);
    let spot = g.referee.set_piece_spot();
    g.situation.players[1].torso = Vec3::new(4.5, 9.0, 0.35);
    // During the pause nobody is moved and the ball is not held.
    let orders = g.steps(49);
    assert!(orders.is_empty(), "{orders:?}");
    // Then the opponent is cleared and the ball kept at the spot.
    g.ball(4.1, 9.5, R);
    let orders = g.step();
    let to = moved(&orders, 2).expect("the opponent is moved");
    assert!(((to - spot).xy().norm() - 2.5).abs() < 1e-9);
    assert_eq!(placed_ball(&orders), Some(spot));
    // A touch within 0.03 s of the pause's end does not count yet; a later one ends it.
    g.touch(1);
    assert_eq!(g.mode(), PlayMode::KickInLeft);
    g.step();
    g.touch(1);
    assert_eq!(g.mode(), PlayMode::PlayOn);
}

#[test]
fn an_untaken_set_piece_is_a_dropped_ball_after_fifteen_seconds_with_both_teams_cleared() {
    let mut g = Game::new(PlayMode::FreeKickRight);
    g.ball(-14.5, 0.5, R);
    g.referee.mode_seen = PlayMode::BeforeKickOff; // as if a trainer set the mode
    g.situation.players[0].torso = Vec3::new(-13.0, 3.5, 0.35);
    g.steps(750);
    assert_eq!(g.mode(), PlayMode::FreeKickRight);
    let orders = g.step();
    assert_eq!(g.mode(), PlayMode::PlayOn);
    // Inside the left penalty area: dropped at the area's front corner.
    let spot = Vec3::new(-13.2, 3.0, R);
    assert_eq!(placed_ball(&orders), Some(spot));
    assert!(((moved(&orders, 1).unwrap() - spot).xy().norm() - 2.5).abs() < 1e-9);
}

#[test]
fn a_goal_kick_clears_the_area_and_plays_on_once_the_ball_is_out_of_it() {
    let mut g = Game::new(PlayMode::PlayOn);
    g.touch(2);
    g.ball(-15.3, 4.0, R); // right attacked the -x goal: goal kick left
    g.step();
    assert_eq!(g.mode(), PlayMode::GoalKickLeft);
    g.situation.players[1].torso = Vec3::new(-14.0, 1.0, 0.35);
    g.ball(-14.0, 0.0, R);
    g.steps(50);
    let orders = g.step();
    let to = moved(&orders, 2).expect("the attacker leaves the area");
    assert!((to.x - (-13.2 + 2.5)).abs() < 1e-9);
    g.touch(1);
    assert_eq!(g.mode(), PlayMode::GoalKickLeft, "still inside the area");
    g.ball(-12.0, 0.0, R);
    g.step();
    assert_eq!(g.mode(), PlayMode::PlayOn);
}

#[test]
fn the_kicker_touching_twice_before_anyone_else_gives_the_opponents_a_free_kick() {
    let mut g = Game::new(PlayMode::KickOffLeft);
    g.touch(1);
    assert_eq!(g.mode(), PlayMode::PlayOn);
    g.touch(1); // the same contact going on
    g.step(); // contact ends
    g.ball(0.8, 0.0, R);
    let orders = g.touch(1);
    assert_eq!(g.mode(), PlayMode::FreeKickRight);
    assert_eq!(placed_ball(&orders), Some(Vec3::new(0.8, 0.0, R)));
    assert_eq!(g.game.fouls.len(), 1);
    assert_eq!(g.game.fouls[0].kind, FoulKind::KickOff);
    // A touch by someone else in between lifts the watch.
    let mut g = Game::new(PlayMode::KickOffLeft);
    g.touch(1);
    g.step();
    g.touch(2);
    g.step();
    g.touch(1);
    assert_eq!(g.mode(), PlayMode::PlayOn);
}

#[test]
fn a_goal_straight_from_an_indirect_free_kick_is_a_goal_kick_a_direct_one_counts() {
    for (mode, scores) in [
        (PlayMode::FreeKickLeft, false),
        (PlayMode::DirectFreeKickLeft, true),
    ] {
        let mut g = Game::new(mode);
        g.referee.mode_seen = PlayMode::PlayOn;
        g.ball(10.0, 0.0, R);
        g.steps(52);
        g.touch(1);
        assert_eq!(g.mode(), PlayMode::PlayOn);
        g.ball(15.3, 0.0, 0.3);
        g.step();
        let expected = if scores {
            PlayMode::GoalLeft
        } else {
            PlayMode::GoalKickRight
        };
        assert_eq!(g.mode(), expected, "after {mode:?}");
    }
}

#[test]
fn before_kick_off_players_leave_the_opponents_half_and_the_automatic_kick_off_waits() {
    let mut g = Game::new(PlayMode::BeforeKickOff);
    g.config.automatic_kick_off = true;
    g.situation.players[0].torso = Vec3::new(2.0, 1.0, 0.35);
    let orders = g.step();
    assert_eq!(moved(&orders, 1), Some(Vec3::new(-2.5, 1.0, 0.35)));
    assert_eq!(moved(&orders, 2), None);
    g.steps(1498);
    assert_eq!(g.mode(), PlayMode::BeforeKickOff);
    assert_eq!(
        g.game.game_time, 0.0,
        "the clock stands before the kick-off"
    );
    g.step();
    assert_eq!(g.mode(), PlayMode::KickOffLeft);
    // With StartAnyFieldPosition nobody is moved.
    let mut g = Game::new(PlayMode::BeforeKickOff);
    g.config.start_any_field_position = true;
    g.situation.players[0].torso = Vec3::new(2.0, 1.0, 0.35);
    assert_eq!(moved(&g.step(), 1), None);
}

#[test]
fn halves_alternate_the_kick_off_and_the_game_ends_at_full_time() {
    let mut g = Game::new(PlayMode::BeforeKickOff);
    g.game.kick_off(None);
    assert_eq!(g.mode(), PlayMode::KickOffLeft);
    g.touch(1);
    g.game.game_time = 299.99;
    g.step();
    assert_eq!((g.game.half, g.mode()), (2, PlayMode::BeforeKickOff));
    g.game.kick_off(None);
    assert_eq!(g.mode(), PlayMode::KickOffRight);
    g.touch(2);
    g.game.game_time = 599.99;
    g.step();
    assert_eq!(g.mode(), PlayMode::GameOver);
    let t = g.game.game_time;
    g.steps(10);
    assert_eq!(g.game.game_time, t, "the clock stops at game over");
    assert!(!g.referee.quit_due(&g.config));
    g.config.automatic_quit = true;
    g.steps(500);
    assert!(g.referee.quit_due(&g.config));
    // A single half ends the game at half time.
    let mut g = Game::new(PlayMode::PlayOn);
    g.config.single_half_time = true;
    g.game.game_time = 299.99;
    g.step();
    assert_eq!(g.mode(), PlayMode::GameOver);
}

#[test]
fn a_pass_mode_is_granted_only_near_a_still_ball_with_no_opponent_close() {
    let mut g = Game::new(PlayMode::PlayOn);
    g.situation.players[0].torso = Vec3::new(0.3, 0.0, 0.35);
    g.situation.players[1].torso = Vec3::new(0.9, 0.0, 0.35);
    g.situation.pass_requests = vec![AgentId(1)];
    g.step();
    assert_eq!(g.mode(), PlayMode::PlayOn, "an opponent within 1 m");
    g.situation.players[1].torso = Vec3::new(3.0, 0.0, 0.35);
    g.situation.ball_velocity = Vec3::new(0.2, 0.0, 0.0);
    g.situation.pass_requests = vec![AgentId(1)];
    g.step();
    assert_eq!(g.mode(), PlayMode::PlayOn, "the ball is rolling");
    g.situation.ball_velocity = Vec3::zeros();
    g.situation.pass_requests = vec![AgentId(1)];
    g.step();
    assert_eq!(g.mode(), PlayMode::PassLeft);
    // Opponents are kept 1 m away from the ball while it lasts.
    g.situation.players[1].torso = Vec3::new(0.5, 0.0, 0.35);
    let to = moved(&g.step(), 2).expect("the opponent is kept away");
    assert!((to.xy().norm() - 1.0).abs() < 1e-9);
    g.situation.players[1].torso = Vec3::new(3.0, 0.0, 0.35);
    // It ends after PassModeDuration; a new request must wait PassModeRetryWaitTime.
    g.steps(200);
    assert_eq!(g.mode(), PlayMode::PlayOn);
    g.situation.pass_requests = vec![AgentId(1)];
    g.step();
    assert_eq!(g.mode(), PlayMode::PlayOn, "too soon after the last one");
    // Meanwhile a goal by the passing team needs the ball cleared to score.
    assert!(g.game.pass_mode_score_wait[0].is_some());
    g.situation.ball_velocity = Vec3::new(5.0, 0.0, 0.0);
    g.ball(15.3, 0.0, R);
    g.step();
    assert_eq!(g.mode(), PlayMode::GoalKickRight);
}

#[test]
fn after_a_pass_mode_two_teammates_touching_a_moved_ball_clear_it_to_score() {
    let mut g = Game::new(PlayMode::PlayOn);
    g.situation.players[0].torso = Vec3::new(0.3, 0.0, 0.35);
    g.situation.pass_requests = vec![AgentId(1)];
    g.step();
    assert_eq!(g.mode(), PlayMode::PassLeft);
    // The pass: the ball rolls, the mode ends at once.
    g.situation.ball_velocity = Vec3::new(1.0, 0.0, 0.0);
    g.touch(1);
    assert_eq!(g.mode(), PlayMode::PlayOn);
    g.ball(3.0, 0.0, R);
    g.touch(3);
    assert!(g.game.pass_mode_score_wait[0].is_none(), "cleared to score");
    g.ball(15.3, 0.0, R);
    g.step();
    assert_eq!(g.mode(), PlayMode::GoalLeft);
}

#[test]
fn a_foul_is_recorded_and_the_offender_held_then_put_beside_the_field() {
    let mut g = Game::new(PlayMode::PlayOn);
    g.situation.players[2].torso = Vec3::new(-3.0, 2.0, 0.1); // lying on the ground
    g.steps(750);
    assert!(g.game.fouls.is_empty(), "15 s on the ground are allowed");
    let orders = g.step();
    assert_eq!(g.game.fouls.len(), 1);
    let foul = &g.game.fouls[0];
    assert_eq!(
        (foul.kind, foul.side, foul.unum),
        (FoulKind::Incapable, Side::Left, 3)
    );
    assert_eq!(moved(&orders, 3), Some(Vec3::new(-3.0, 2.0, 1.0)));
    let orders = g.steps(24);
    assert_eq!(
        moved(&orders, 3),
        Some(Vec3::new(-3.0, 2.0, 1.0)),
        "held for 0.5 s"
    );
    let orders = g.step();
    let put = moved(&orders, 3).expect("put down after the hold");
    assert!((put.y - 10.4).abs() < 1e-9 && put.x < 0.0, "{put:?}");
    // No fouls are judged while the game is paused.
    let mut g = Game::new(PlayMode::BeforeKickOff);
    g.situation.players[0].torso = Vec3::new(-3.0, 2.0, 0.1);
    g.steps(800);
    assert!(g.game.fouls.is_empty());
}

#[test]
fn a_set_piece_set_by_a_trainer_is_taken_where_the_ball_is() {
    let mut g = Game::new(PlayMode::PlayOn);
    g.ball(5.0, -3.0, R);
    g.game.set_play_mode(PlayMode::CornerKickRight);
    let orders = g.steps(51);
    assert_eq!(placed_ball(&orders), Some(Vec3::new(5.0, -3.0, R)));
}
