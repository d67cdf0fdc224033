//! `(scene rsg/agent/nao/nao.rsg)` or `(scene rsg/agent/nao/nao_hetero.rsg N)`: import a robot.

use sexp::List;

use super::EffectorContext;

/// The robot type a scene path and its parameters ask for, or `None` for anything we do not serve.
pub fn robot_type_of_scene(path: &str, parameter: Option<&str>) -> Option<u8> {
    match path {
        "rsg/agent/nao/nao.rsg" => Some(0),
        "rsg/agent/nao/nao_hetero.rsg" => {
            let robot_type: u8 = parameter?.parse().ok()?;
            (robot_type < nao::ROBOT_TYPE_COUNT).then_some(robot_type)
        }
        _ => None,
    }
}

/// Queues the import for the next pre-physics phase.
pub fn realise(ctx: &mut EffectorContext<'_>, list: &List<'_, '_>) {
    let agent = ctx.agent.id.0;
    if ctx.agent.body.is_some() {
        tracing::warn!(agent, "second scene ignored: the agent already has a robot");
        return;
    }
    let path = list.atom_arg(0).and_then(|a| a.as_str()).unwrap_or("");
    let parameter = list.atom_arg(1).and_then(|a| a.as_str());
    match robot_type_of_scene(path, parameter) {
        Some(robot_type) => ctx.agent.deferred.scene = Some(robot_type),
        None => tracing::error!(
            agent,
            path,
            ?parameter,
            "scene not available: use rsg/agent/nao/nao.rsg or rsg/agent/nao/nao_hetero.rsg 0..4"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_paths() {
        assert_eq!(robot_type_of_scene("rsg/agent/nao/nao.rsg", None), Some(0));
        assert_eq!(
            robot_type_of_scene("rsg/agent/nao/nao_hetero.rsg", Some("4")),
            Some(4)
        );
        assert_eq!(
            robot_type_of_scene("rsg/agent/nao/nao_hetero.rsg", Some("5")),
            None
        );
        assert_eq!(
            robot_type_of_scene("rsg/agent/nao/nao_hetero.rsg", None),
            None
        );
        assert_eq!(robot_type_of_scene("rsg/agent/soccerbot.rsg", None), None);
    }
}
