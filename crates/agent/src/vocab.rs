//! The typed vocabulary both doors of the kick student use instead of strings: play modes and
//! sides (the `protocol` crate's, which the server speaks too), and the joint perceptor and
//! effector names of each NAO type.

pub use protocol::{PlayMode, Side};

/// One hinge joint of a NAO as the wire names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointName {
    /// The `HJ` perceptor name (`llj3`).
    pub perceptor: &'static str,
    /// The velocity effector name (`lle3`).
    pub effector: &'static str,
}

const fn j(perceptor: &'static str, effector: &'static str) -> JointName {
    JointName {
        perceptor,
        effector,
    }
}

/// The leg joints of types 0..3 (six per leg): left leg first, then the right.
const LEGS_6: [JointName; 12] = [
    j("llj1", "lle1"),
    j("llj2", "lle2"),
    j("llj3", "lle3"),
    j("llj4", "lle4"),
    j("llj5", "lle5"),
    j("llj6", "lle6"),
    j("rlj1", "rle1"),
    j("rlj2", "rle2"),
    j("rlj3", "rle3"),
    j("rlj4", "rle4"),
    j("rlj5", "rle5"),
    j("rlj6", "rle6"),
];

/// The leg joints of type 4 (seven per leg, the seventh is the toe): left leg first.
const LEGS_7: [JointName; 14] = [
    j("llj1", "lle1"),
    j("llj2", "lle2"),
    j("llj3", "lle3"),
    j("llj4", "lle4"),
    j("llj5", "lle5"),
    j("llj6", "lle6"),
    j("llj7", "lle7"),
    j("rlj1", "rle1"),
    j("rlj2", "rle2"),
    j("rlj3", "rle3"),
    j("rlj4", "rle4"),
    j("rlj5", "rle5"),
    j("rlj6", "rle6"),
    j("rlj7", "rle7"),
];

/// The head and arm joints every type has.
const UPPER: [JointName; 10] = [
    j("hj1", "he1"),
    j("hj2", "he2"),
    j("raj1", "rae1"),
    j("raj2", "rae2"),
    j("raj3", "rae3"),
    j("raj4", "rae4"),
    j("laj1", "lae1"),
    j("laj2", "lae2"),
    j("laj3", "lae3"),
    j("laj4", "lae4"),
];

/// A NAO hetero type, 0..=4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RobotType(u8);

impl RobotType {
    /// Type 4, with toes: the kick student's robot.
    pub const TOES: RobotType = RobotType(4);

    /// The type `n`, if it exists.
    pub fn new(n: u8) -> Option<RobotType> {
        (n <= 4).then_some(RobotType(n))
    }

    /// The type number.
    pub fn number(self) -> u8 {
        self.0
    }

    /// The leg joints, left leg first (le1..le6, and le7 on type 4).
    pub fn leg_joints(self) -> &'static [JointName] {
        if self.0 == 4 { &LEGS_7 } else { &LEGS_6 }
    }

    /// The head and arm joints.
    pub fn upper_joints(self) -> &'static [JointName] {
        &UPPER
    }

    /// Where a leg joint is in [`RobotType::leg_joints`], by perceptor name.
    pub fn leg_index(self, perceptor: &[u8]) -> Option<usize> {
        self.leg_joints()
            .iter()
            .position(|n| n.perceptor.as_bytes() == perceptor)
    }

    /// The force perceptors of the feet (`lf`, `rf`, and the toes `lf1`, `rf1` on type 4).
    pub fn foot_sensors(self) -> &'static [&'static str] {
        if self.0 == 4 {
            &["lf", "rf", "lf1", "rf1"]
        } else {
            &["lf", "rf"]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_4_has_fourteen_leg_joints_with_toes() {
        let t = RobotType::TOES;
        assert_eq!(t.leg_joints().len(), 14);
        assert_eq!(t.leg_joints()[6], j("llj7", "lle7"));
        assert_eq!(t.leg_index(b"rlj1"), Some(7));
        assert_eq!(RobotType::new(0).unwrap().leg_joints().len(), 12);
        assert!(RobotType::new(5).is_none());
    }
}
