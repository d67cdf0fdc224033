//! Islands: bodies connected by joints and contacts, found by union-find, and the step of each
//! awake island (its rows, its LCP, the force feedback and the integration).

use super::Stepper;
use super::integrate::{V6, integrate, inv_mass_times, island_body};
use super::rows::{self, Assembly, NodeOrigin};
use crate::grouped::Grouped;
use crate::model::Model;
use crate::solver::{
    ConstraintNode, IslandBody, RowState, Workspace, constraint_accelerations, solve_island,
};
use crate::state::{ContactKey, State};
use crate::{Mat3, PhysicsError, SurfaceParams, Vec3};

/// Bodies, joints and contacts grouped by island (each list in index order), reused across steps.
#[derive(Debug, Default)]
pub(super) struct IslandLists {
    /// Island of each body, numbered in order of the island's smallest body.
    body_island: Vec<usize>,
    /// The body islands `members` and `joints` were grouped for, with the joint set
    /// (`Model::joints_id`): while neither changes (a robot standing on its feet), the grouping
    /// stays.
    grouped_island: Vec<usize>,
    grouped_joints: Option<u64>,
    /// `Some((joints_id, body count))` when the last step's islands were the joint components
    /// alone (no contact between two bodies): a step whose contacts join no two bodies either, with
    /// the same joints and bodies, has the same islands and groupings of bodies and joints.
    joints_only: Option<(u64, usize)>,
    /// Island number of each union-find root.
    root_slot: Vec<usize>,
    members: Grouped,
    joints: Grouped,
    contacts: Grouped,
}

/// Buffers of one island's step, reused across islands and steps.
#[derive(Debug, Default)]
pub(super) struct IslandScratch {
    nodes: Vec<ConstraintNode>,
    origins: Vec<NodeOrigin>,
    extra_torque: Vec<Vec3>,
    bodies: Vec<IslandBody>,
    lambda: Vec<[f64; 6]>,
    constraint_force: Vec<V6>,
    states: Vec<[RowState; 6]>,
    /// Rotation matrix of each island body (island-local), computed once for the joint rows and the
    /// world inertias.
    rots: Vec<Mat3>,
}

/// One island: its bodies, joints and contacts (indices into the model and the state, in index
/// order), and every body's island-local index.
pub(super) struct Island<'a> {
    pub bodies: &'a [usize],
    pub joints: &'a [usize],
    pub contacts: &'a [usize],
    pub local: &'a [usize],
    /// The bodies of every contact of the step (indexed as `State::contacts`).
    pub contact_bodies: &'a [super::ContactBodies],
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

fn union(parent: &mut [usize], a: usize, b: usize) {
    let ra = find(parent, a);
    let rb = find(parent, b);
    // The smaller index becomes the root, so island order never depends on insertion order.
    if ra < rb {
        parent[rb] = ra;
    } else if rb < ra {
        parent[ra] = rb;
    }
}

impl Stepper {
    /// Find the islands and step every one with an awake body (waking its sleeping bodies).
    pub(super) fn step_islands(
        &mut self,
        model: &Model,
        state: &mut State,
        h: f64,
    ) -> Result<(), PhysicsError> {
        let nb = state.bodies.len();
        let mut lists = std::mem::take(&mut self.islands);
        let joins = |&(a, b): &super::ContactBodies| a.is_some() && b.is_some();
        let joints_only = !self.contact_bodies.iter().any(joins);
        let key = (model.joints_id, nb);
        if !(joints_only && lists.joints_only == Some(key)) {
            self.find_islands(model, nb, &mut lists);
            lists.joints_only = joints_only.then_some(key);
        }
        let island_count = lists.members.groups();
        let body_island = &lists.body_island;
        lists.contacts.build(
            island_count,
            self.contact_bodies
                .iter()
                .enumerate()
                .filter_map(|(ci, &(ba, bb))| ba.or(bb).map(|body| (body_island[body], ci))),
        );
        let mut new_contact_states = std::mem::take(&mut self.contact_states_next);
        new_contact_states.clear();
        let mut local = std::mem::take(&mut self.local);
        local.clear();
        local.resize(nb, usize::MAX);
        let mut result = Ok(());
        for isl in 0..island_count {
            let bodies = lists.members.group(isl);
            if !bodies.iter().any(|&b| state.bodies[b].enabled) {
                continue;
            }
            for &b in bodies {
                state.bodies[b].wake_in_island();
            }
            for (k, &b) in bodies.iter().enumerate() {
                local[b] = k;
            }
            let island = Island {
                bodies,
                joints: lists.joints.group(isl),
                contacts: lists.contacts.group(isl),
                local: &local,
                contact_bodies: &self.contact_bodies,
            };
            let buffers = Buffers {
                ws: &mut self.ws,
                scratch: &mut self.island,
                keys: &self.contact_keys,
                surfaces: &self.contact_surfaces,
                new_contact_states: &mut new_contact_states,
            };
            if let Err(e) = step_island(model, state, h, &island, buffers) {
                result = Err(e);
                break;
            }
        }
        new_contact_states.sort_unstable_by_key(|x| x.0);
        self.contact_states_next = std::mem::replace(&mut state.contact_states, new_contact_states);
        self.islands = lists;
        self.local = local;
        result
    }

    /// Number the islands (`lists.body_island`) and group the bodies and joints by island.
    fn find_islands(&mut self, model: &Model, nb: usize, lists: &mut IslandLists) {
        let mut parent = std::mem::take(&mut self.parent);
        parent.clear();
        // The joints' components are the model's (each body points at its root, the smallest
        // body of its component); the contacts join them. Every root is the smallest body of its
        // set, whatever the order of the unions, so the islands are those of uniting all pairs.
        parent.extend_from_slice(&model.joint_root);
        for &bodies in &self.contact_bodies {
            if let (Some(a), Some(b)) = bodies {
                union(&mut parent, a, b);
            }
        }
        // Island members in body order; islands in order of their smallest body.
        let mut island_of = std::mem::take(&mut self.island_of);
        island_of.clear();
        island_of.extend((0..nb).map(|i| find(&mut parent, i)));
        lists.root_slot.clear();
        lists.root_slot.resize(nb, usize::MAX);
        lists.body_island.clear();
        let mut island_count = 0;
        for &r in island_of.iter() {
            if lists.root_slot[r] == usize::MAX {
                lists.root_slot[r] = island_count;
                island_count += 1;
            }
            lists.body_island.push(lists.root_slot[r]);
        }
        let body_island = &lists.body_island;
        if lists.grouped_joints != Some(model.joints_id) || lists.grouped_island != *body_island {
            lists
                .members
                .build(island_count, body_island.iter().copied().zip(0..nb));
            lists.joints.build(
                island_count,
                model
                    .joints
                    .iter()
                    .enumerate()
                    .filter(|(_, j)| j.body_a != usize::MAX)
                    .map(|(ji, j)| (body_island[j.body_a], ji)),
            );
            lists.grouped_island.clone_from(body_island);
            lists.grouped_joints = Some(model.joints_id);
        }
        self.parent = parent;
        self.island_of = island_of;
    }
}

/// What an island's step works in: the stepper's buffers and this step's contact keys and surfaces.
struct Buffers<'a> {
    ws: &'a mut Workspace,
    scratch: &'a mut IslandScratch,
    keys: &'a [ContactKey],
    surfaces: &'a [SurfaceParams],
    /// The contacts' row states of this step, for the next step's warm starts.
    new_contact_states: &'a mut Vec<(ContactKey, [RowState; 6])>,
}

/// Step one island: rows, external forces, the LCP, force feedback and warm starts, integration.
fn step_island(
    model: &Model,
    state: &mut State,
    h: f64,
    island: &Island,
    buffers: Buffers,
) -> Result<(), PhysicsError> {
    let fps = 1.0 / h;
    let Buffers {
        ws,
        scratch,
        keys,
        surfaces,
        new_contact_states,
    } = buffers;
    let IslandScratch {
        nodes,
        origins,
        extra_torque,
        bodies: island_bodies,
        lambda,
        constraint_force,
        states,
        rots,
    } = scratch;
    let bodies = island.bodies;
    rots.clear();
    for &bi in bodies {
        rots.push(state.bodies[bi].rot.to_rotation_matrix().into_inner());
    }
    let out = Assembly {
        nodes,
        origins,
        extra_torque,
    };
    let used = rows::assemble(model, state, island, surfaces, rots, fps, out);
    // External forces: user forces, gravity, drag, gyroscopic torque, motor-at-stop torques.
    let gravity = model.params.gravity;
    let gyro = model.params.gyroscopic;
    island_bodies.clear();
    for (k, &bi) in bodies.iter().enumerate() {
        island_bodies.push(island_body(
            &model.bodies[bi],
            &state.bodies[bi],
            &rots[k],
            &extra_torque[k],
            gravity,
            gyro,
        ));
    }
    let nodes = &nodes[..used];
    // The solver sets every force of `lambda`, and `constraint_accelerations` gives every body's
    // constraint acceleration (the solver's own buffer, as a rule); an island without constraints
    // gets none.
    lambda.resize(nodes.len(), [0.0; 6]);
    let constraint_acc: &[V6] = if nodes.is_empty() {
        constraint_force.clear();
        constraint_force.resize(bodies.len(), V6::zeros());
        constraint_force
    } else {
        rows::warm_starts(state, keys, origins, states);
        let outcome = solve_island(
            island_bodies,
            nodes,
            h,
            states,
            lambda,
            model.params.tree_solver,
            ws,
        )
        .ok_or_else(|| state.poison("singular constraint system".into()))?;
        state.stats.islands += 1;
        state.stats.rows += nodes.iter().map(|n| n.len).sum::<usize>();
        state.stats.factorizations += outcome.factorizations;
        state.stats.capped += usize::from(outcome.capped);
        let all_bodies = &model.bodies;
        let inv_mass_times = |k: usize, f: &V6| {
            let (lin, ang) = (f.fixed_rows::<3>(0).into(), f.fixed_rows::<3>(3).into());
            inv_mass_times(&all_bodies[bodies[k]], &rots[k], &lin, &ang)
        };
        let acc = constraint_accelerations(
            island_bodies,
            inv_mass_times,
            nodes,
            lambda,
            ws,
            &outcome,
            constraint_force,
        );
        for (k, node) in nodes.iter().enumerate() {
            match origins[k] {
                NodeOrigin::Joint(ji) => state.joint_states[ji] = states[k],
                NodeOrigin::Contact(ci, a_is_geom_a) => {
                    // Linear part of J_a^T lambda: the force this contact puts on body a.
                    let mut lin = Vec3::zeros();
                    for (r, lam) in lambda[k].iter().enumerate().take(node.len) {
                        for j in 0..3 {
                            lin[j] += node.ja[(r, j)] * lam;
                        }
                    }
                    state.contacts[ci].force_on_a = if a_is_geom_a { lin } else { -lin };
                    new_contact_states.push((keys[ci], states[k]));
                }
            }
        }
        acc
    };
    // Semi-implicit Euler: velocities first, then positions with the new velocities.
    for (k, &bi) in bodies.iter().enumerate() {
        // v += h M^-1 (f_ext + J^T lambda), the constraint part as the solver computed it.
        let acc = island_bodies[k].free_acc + constraint_acc[k];
        integrate(&mut state.bodies[bi], &acc, h);
    }
    Ok(())
}
