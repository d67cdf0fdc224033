//! Arbitrary input never panics the transcript reader, the message reader or the model parser.

use nao::RobotModel;
use nao::replay::{Transcript, sexpr::parse_message};
use proptest::prelude::*;

proptest! {
    #[test]
    fn transcript_reader_never_panics(text in "[0-9a-zA-Z()\\t\\n\\\\ .>SC-]{0,300}") {
        let _ = Transcript::parse(&text, "A1");
    }

    #[test]
    fn message_reader_never_panics(text in "\\PC{0,200}") {
        let _ = parse_message(&text);
    }

    #[test]
    fn model_parser_never_panics(text in "\\PC{0,200}") {
        let _ = RobotModel::from_toml_str(&text);
    }
}
