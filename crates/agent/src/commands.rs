//! Effector commands: one message an agent sends in a cycle, built with [`sexp::Writer`].

use sexp::Writer;

/// The scene file of NAO type 0 (`(scene rsg/agent/nao/nao.rsg)`).
pub const NAO_SCENE: &str = "rsg/agent/nao/nao.rsg";
/// The scene file of the heterogeneous NAO types (`(scene rsg/agent/nao/nao_hetero.rsg T)`).
pub const NAO_HETERO_SCENE: &str = "rsg/agent/nao/nao_hetero.rsg";

/// A message of effector commands, written into a reused buffer.
///
/// ```
/// let mut c = agent::Commands::new();
/// c.joint("he1", 0.5).syn();
/// assert_eq!(c.as_bytes(), b"(he1 0.5)(syn)");
/// ```
#[derive(Clone, Debug, Default)]
pub struct Commands {
    writer: Writer,
}

impl Commands {
    /// An empty message.
    pub fn new() -> Self {
        Self::default()
    }

    /// Empties the message for the next cycle.
    pub fn clear(&mut self) -> &mut Self {
        self.writer.clear();
        self
    }

    /// The bytes to send.
    pub fn as_bytes(&self) -> &[u8] {
        self.writer.as_bytes()
    }

    /// True when no command has been added.
    pub fn is_empty(&self) -> bool {
        self.writer.is_empty()
    }

    /// `(scene PATH)`: load a robot from an rsg file.
    pub fn scene(&mut self, path: &str) -> &mut Self {
        self.writer.open("scene").atom(path).close();
        self
    }

    /// The scene of NAO robot type `robot_type` (0 uses `nao.rsg`, 1..4 `nao_hetero.rsg T`, as the
    /// usual agents do).
    pub fn nao_scene(&mut self, robot_type: u8) -> &mut Self {
        if robot_type == 0 {
            self.scene(NAO_SCENE)
        } else {
            self.writer
                .open("scene")
                .atom(NAO_HETERO_SCENE)
                .int(i64::from(robot_type))
                .close();
            self
        }
    }

    /// `(init (unum N)(teamname NAME))`: join a team (unum 0 = the lowest free number).
    pub fn init(&mut self, unum: u8, team: &str) -> &mut Self {
        self.writer
            .open("init")
            .child("unum")
            .int(i64::from(unum))
            .close();
        // The original's agents glue the second sub-list to the first; the server accepts both.
        self.writer.open("teamname").atom(team).close().close();
        self
    }

    /// `(beam X Y ROT)`: place the robot on the own half before kick-off (degrees).
    pub fn beam(&mut self, x: f32, y: f32, rotation_deg: f32) -> &mut Self {
        self.writer.open("beam");
        self.number(x).number(y).number(rotation_deg);
        self.writer.close();
        self
    }

    /// `(NAME VELOCITY)`: a hinge joint effector (e.g. `he1`, `lle4`) at this speed in rad/s.
    pub fn joint(&mut self, effector: &str, velocity: f32) -> &mut Self {
        self.writer.open(effector);
        self.number(velocity);
        self.writer.close();
        self
    }

    /// `(say MESSAGE)`: shout a message (the server checks its length and characters).
    pub fn say(&mut self, message: &str) -> &mut Self {
        self.writer.open("say").atom(message).close();
        self
    }

    /// `(syn)`: done for this cycle (needed in sync mode, harmless otherwise).
    pub fn syn(&mut self) -> &mut Self {
        self.writer.open("syn").close();
        self
    }

    /// Appends raw command text (for effectors this builder does not know).
    pub fn raw(&mut self, text: &str) -> &mut Self {
        self.writer.raw(text.as_bytes());
        self
    }

    /// Writes ` value` in the shortest form that reads back exactly.
    fn number(&mut self, value: f32) -> &mut Self {
        let value = if value.is_finite() { value } else { 0.0 };
        self.writer.raw(b" ").raw(format!("{value}").as_bytes());
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builds_the_usual_start_up_messages() {
        let mut c = Commands::new();
        c.nao_scene(4);
        assert_eq!(c.as_bytes(), b"(scene rsg/agent/nao/nao_hetero.rsg 4)");
        c.clear().nao_scene(0);
        assert_eq!(c.as_bytes(), b"(scene rsg/agent/nao/nao.rsg)");
        c.clear().init(1, "Test").syn();
        assert_eq!(c.as_bytes(), b"(init (unum 1)(teamname Test))(syn)");
        c.clear().beam(-0.2, 0.0, 0.0).syn();
        assert_eq!(c.as_bytes(), b"(beam -0.2 0 0)(syn)");
        c.clear()
            .syn()
            .joint("lle2", -0.25)
            .joint("rle6", f32::NAN)
            .say("hi");
        assert_eq!(c.as_bytes(), b"(syn)(lle2 -0.25)(rle6 0)(say hi)");
    }
}
