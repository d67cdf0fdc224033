//! Narrow phase: the contact manifolds of the broad phase's pairs, with their warm-start keys and
//! mixed surfaces.

use super::Stepper;
use crate::collision::{self, Contact};
use crate::model::Model;
use crate::state::State;
use crate::{GeomId, SurfaceParams, Vec3};

impl Stepper {
    /// Contacts of the current poses. Geom poses are current already: the last step updated those
    /// of the bodies it moved, and a teleport updates the moved body's.
    pub(super) fn collide(&mut self, model: &Model, state: &mut State) {
        state.contacts.clear();
        self.contact_keys.clear();
        self.contact_surfaces.clear();
        self.contact_bodies.clear();
        let pairs = self.candidate_pairs(model, state);
        let max = model.params.max_contacts_per_pair.min(16);
        let mut raw = std::mem::take(&mut self.raw);
        for &(i, j) in &pairs {
            let (ga, gb) = (&model.geoms[i], &model.geoms[j]);
            raw.clear();
            collision::collide(
                &ga.shape,
                &state.geom_poses[i],
                &gb.shape,
                &state.geom_poses[j],
                max,
                &mut raw,
            );
            if raw.is_empty() {
                continue;
            }
            let surface = SurfaceParams::mix(&ga.surface, &gb.surface);
            let bodies = (model.geom_body_index(i), model.geom_body_index(j));
            for (k, c) in raw.iter().enumerate() {
                state.contacts.push(Contact {
                    geom_a: GeomId(i as u32),
                    geom_b: GeomId(j as u32),
                    point: c.point.into(),
                    normal: c.normal,
                    depth: c.depth.max(0.0),
                    force_on_a: Vec3::zeros(),
                });
                self.contact_keys.push((i as u32, j as u32, k as u32));
                self.contact_surfaces.push(surface);
                self.contact_bodies.push(bodies);
            }
        }
        self.raw = raw;
        self.pairs = pairs;
        let contacts = &state.contacts;
        state.contacts_by_geom.build(
            model.geoms.len(),
            contacts
                .iter()
                .enumerate()
                .flat_map(|(ci, c)| [(c.geom_a.index(), ci), (c.geom_b.index(), ci)]),
        );
    }
}
