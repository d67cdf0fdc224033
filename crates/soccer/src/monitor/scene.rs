//! The monitor's scene graph: the three node kinds the original describes (transforms, meshes,
//! lights), what each remembers between messages, and how a node is written in a full state or
//! in an incremental update.

use physics::{BodyId, Iso3, World};
use sexp::Writer;

use protocol::Side;

/// A transform element changes "enough" to be re-sent when it moves by more than this.
pub const SLT_CHANGE: f32 = 0.005;

/// A 4x4 matrix in the original's column-major `salt::Matrix` order (translation in 12..14).
pub type Matrix = [f32; 16];

/// The identity matrix.
pub const IDENTITY: Matrix = translation(0.0, 0.0, 0.0);

/// A pure translation.
pub const fn translation(x: f32, y: f32, z: f32) -> Matrix {
    [
        1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, x, y, z, 1.0,
    ]
}

/// `pose` as the original's float matrix.
pub fn matrix_of(pose: &Iso3) -> Matrix {
    let h = pose.to_homogeneous();
    let mut m = [0.0f32; 16];
    for (out, v) in m.iter_mut().zip(h.as_slice()) {
        *out = *v as f32;
    }
    m
}

/// Where a transform's matrix comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Pose {
    /// A fixed local transform.
    Fixed(Matrix),
    /// The world pose of a physics body (its parents are identities).
    Body(BodyId),
}

/// One entry of a mesh's material list.
#[derive(Clone, Debug, PartialEq)]
pub enum Material {
    /// A fixed material name.
    Named(String),
    /// `matTeam` until `init`, then `matLeft` / `matRight`.
    Team,
    /// `matNum` until `init`, then `matNum<unum>`.
    Number,
}

/// When a mesh is visible.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Visibility {
    /// Always shown (or always hidden).
    Fixed(bool),
    /// The trainer's selection marker: shown while its agent is selected.
    WhenSelected,
}

/// A `StaticMesh` (a model file) or an `SMN` (a single-material standard shape).
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// `SMN` (one `sMat`) rather than `StaticMesh` (`resetMaterials`).
    pub single_material: bool,
    /// When it is visible.
    pub visibility: Visibility,
    /// Drawn transparent.
    pub transparent: bool,
    /// The mesh name (`StdUnitBox`, `models/naobody4.obj`, ...).
    pub load: String,
    /// Numbers after the mesh name (`StdCapsule 0.015 0.08`).
    pub params: Vec<f32>,
    /// `sSc`.
    pub scale: [f32; 3],
    /// Materials (one for an SMN).
    pub materials: Vec<Material>,
}

/// What a node is.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// `TRF`: a transform.
    Transform(Pose),
    /// `Light`: diffuse, ambient and specular colours.
    Light([[f32; 4]; 3]),
    /// A mesh.
    Mesh(Mesh),
}

/// A node with what this monitor was last told about it.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// Its kind and data.
    pub kind: Kind,
    /// Children in the original's order.
    pub children: Vec<Node>,
    /// The matrix last sent (transforms).
    last_sent: Option<Matrix>,
    /// Visibility last set (meshes).
    visible: Option<bool>,
    /// Visibility set or toggled since the last update (the original reports it in the next
    /// incremental update, not in full states).
    visibility_pending: bool,
}

impl Node {
    /// A node of `kind` with `children`.
    pub fn new(kind: Kind, children: Vec<Node>) -> Node {
        Node {
            kind,
            children,
            last_sent: None,
            visible: None,
            visibility_pending: true,
        }
    }

    /// A transform with children.
    pub fn transform(pose: Pose, children: Vec<Node>) -> Node {
        Node::new(Kind::Transform(pose), children)
    }

    /// A mesh (no children).
    pub fn mesh(mesh: Mesh) -> Node {
        Node::new(Kind::Mesh(mesh), Vec::new())
    }
}

/// What a node needs to know while it is written.
#[derive(Clone, Copy)]
pub struct WriteContext<'a> {
    /// Body poses.
    pub world: &'a World,
    /// The team and uniform number of the agent this subtree belongs to, once `init` succeeded.
    pub team: Option<(Side, u32)>,
    /// Whether the agent this subtree belongs to is the trainer's selected one.
    pub selected: bool,
}

/// Writes `node` (and its children) in the full-state form; remembers the matrices sent.
pub fn write_full(node: &mut Node, ctx: &WriteContext<'_>, w: &mut Writer) {
    w.open("nd");
    match &node.kind {
        Kind::Transform(pose) => {
            let m = current_matrix(pose, ctx.world);
            w.atom("TRF").child("SLT");
            for v in m {
                w.g6(v as f64);
            }
            w.close();
            node.last_sent = Some(m);
        }
        Kind::Light(colours) => {
            w.atom("Light");
            for (name, colour) in ["setDiffuse", "setAmbient", "setSpecular"]
                .iter()
                .zip(colours)
            {
                w.child(name);
                for v in colour {
                    w.g6(*v as f64);
                }
                w.close();
            }
        }
        Kind::Mesh(mesh) => {
            let visible =
                refresh_visibility(mesh, ctx, &mut node.visible, &mut node.visibility_pending);
            w.atom(if mesh.single_material {
                "SMN"
            } else {
                "StaticMesh"
            });
            w.child("setVisible").int(visible as i64).close();
            if mesh.transparent {
                w.child("setTransparent").close();
            }
            w.child("load").atom(&mesh.load);
            for p in &mesh.params {
                w.g6(*p as f64);
            }
            w.close().child("sSc");
            for s in mesh.scale {
                w.g6(s as f64);
            }
            w.close();
            if mesh.single_material {
                w.child("sMat");
            } else {
                w.open("resetMaterials");
            }
            for material in &mesh.materials {
                write_material(material, ctx.team, w);
            }
            w.close();
        }
    }
    for child in &mut node.children {
        write_full(child, ctx, w);
    }
    w.close();
}

/// Writes `node` (and its children) in the update form: a matrix only where some element moved
/// by more than [`SLT_CHANGE`] since it was last sent, a visibility only where it changed.
pub fn write_update(node: &mut Node, ctx: &WriteContext<'_>, w: &mut Writer) {
    w.open("nd");
    match &node.kind {
        Kind::Transform(pose) => {
            let m = current_matrix(pose, ctx.world);
            let changed = node
                .last_sent
                .is_none_or(|last| last.iter().zip(&m).any(|(a, b)| (a - b).abs() > SLT_CHANGE));
            if changed {
                w.child("SLT");
                for v in m {
                    w.g6(v as f64);
                }
                w.close();
                node.last_sent = Some(m);
            }
        }
        Kind::Light(_) => {}
        Kind::Mesh(mesh) => {
            let visible =
                refresh_visibility(mesh, ctx, &mut node.visible, &mut node.visibility_pending);
            w.atom(if mesh.single_material {
                "SMN"
            } else {
                "StaticMesh"
            });
            if node.visibility_pending {
                w.child("setVisible").int(visible as i64).close();
                node.visibility_pending = false;
            }
        }
    }
    for child in &mut node.children {
        write_update(child, ctx, w);
    }
    w.close();
}

fn current_matrix(pose: &Pose, world: &World) -> Matrix {
    match pose {
        Pose::Fixed(m) => *m,
        Pose::Body(body) => matrix_of(&world.body_pose(*body)),
    }
}

/// The mesh's visibility now; a change marks it for the next update.
fn refresh_visibility(
    mesh: &Mesh,
    ctx: &WriteContext<'_>,
    last: &mut Option<bool>,
    pending: &mut bool,
) -> bool {
    let visible = match mesh.visibility {
        Visibility::Fixed(v) => v,
        Visibility::WhenSelected => ctx.selected,
    };
    if last.is_some_and(|l| l != visible) {
        *pending = true;
    }
    *last = Some(visible);
    visible
}

fn write_material(material: &Material, team: Option<(Side, u32)>, w: &mut Writer) {
    match (material, team) {
        (Material::Named(name), _) => {
            w.atom(name);
        }
        (Material::Team, None) => {
            w.atom("matTeam");
        }
        (Material::Team, Some((Side::Left, _))) => {
            w.atom("matLeft");
        }
        (Material::Team, Some((Side::Right, _))) => {
            w.atom("matRight");
        }
        (Material::Number, None) => {
            w.atom("matNum");
        }
        (Material::Number, Some((_, unum))) => {
            w.atom(&format!("matNum{unum}"));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use physics::{BodyDesc, MassProps, WorldParams};

    fn ctx(world: &World) -> WriteContext<'_> {
        WriteContext {
            world,
            team: None,
            selected: false,
        }
    }

    fn text(w: &Writer) -> String {
        String::from_utf8(w.as_bytes().to_vec()).unwrap()
    }

    #[test]
    fn a_matrix_is_resent_only_after_it_moved_more_than_the_threshold() {
        let mut world = World::new(WorldParams::default());
        let body = world.add_body(BodyDesc::new(Iso3::identity(), MassProps::sphere(1.0, 0.1)));
        let mut node = Node::transform(Pose::Body(body), Vec::new());
        let mut w = Writer::new();
        write_full(&mut node, &ctx(&world), &mut w);
        assert!(text(&w).starts_with("(nd TRF (SLT 1 0 0 0"));
        // 4 mm, then another 4 mm: the second crosses 5 mm from what was sent.
        for (x, sent) in [(0.004, false), (0.008, true), (0.009, false)] {
            world.set_body_pose(body, Iso3::translation(x, 0.0, 0.0));
            w.clear();
            write_update(&mut node, &ctx(&world), &mut w);
            assert_eq!(text(&w).contains("(SLT"), sent, "x = {x}: {}", text(&w));
        }
    }

    #[test]
    fn visibility_goes_out_in_the_first_update_and_after_a_toggle() {
        let world = World::new(WorldParams::default());
        let mut node = Node::mesh(Mesh {
            single_material: true,
            visibility: Visibility::WhenSelected,
            transparent: true,
            load: "StdUnitCylinder".into(),
            params: vec![1.0, 1.0],
            scale: [0.2, 0.2, 0.02],
            materials: vec![Material::Named("matSelect".into())],
        });
        let ctx = |selected| WriteContext {
            world: &world,
            team: None,
            selected,
        };
        let mut w = Writer::new();
        write_full(&mut node, &ctx(false), &mut w);
        assert_eq!(
            text(&w),
            "(nd SMN (setVisible 0) (setTransparent) (load StdUnitCylinder 1 1) (sSc 0.2 0.2 0.02) (sMat matSelect))"
        );
        let mut update = |selected| {
            let mut w = Writer::new();
            write_update(&mut node, &ctx(selected), &mut w);
            text(&w)
        };
        assert_eq!(
            update(false),
            "(nd SMN (setVisible 0))",
            "the first update after creation"
        );
        assert_eq!(update(false), "(nd SMN)");
        assert_eq!(update(true), "(nd SMN (setVisible 1))", "selected");
        assert_eq!(update(true), "(nd SMN)");
    }
}
