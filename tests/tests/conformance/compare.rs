//! Message-by-message comparison of our replies with the recorded ones: the same structure, and
//! each perceptor's numbers within its tolerance; the worst deviation of every perceptor is kept
//! for the table.

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::message::{Node, message_structure, number_format, parse};

/// What the numbers must meet (see `docs/conformance.md` for where each figure comes from).
#[derive(Clone, Copy, Debug)]
pub struct Tolerances {
    /// Largest HJ difference in any message, degrees.
    pub hj_deg: f64,
    /// Largest ACC component difference, m/s^2, from message `settled_from` on.
    pub acc: f64,
    /// Largest GYR component difference, deg/s, from message `settled_from` on.
    pub gyr: f64,
    /// The first message the ACC and GYR limits apply to (the robot has landed from its beam).
    pub settled_from: usize,
    /// Largest FRP force difference as a fraction of the recorded force, where that is >= 10 N.
    pub frp_rel: f64,
    /// Largest FRP force difference in newtons where the recorded force is below 10 N.
    pub frp_abs: f64,
}

/// A recorded difference of the original's that we do not model (yet) or do better on: the
/// messages it spans are compared and reported, but do not fail the test.
#[derive(Clone, Debug)]
pub struct KnownDeviation {
    /// The connection (`A1`, `L1`, ...).
    pub conn: &'static str,
    /// First and last message (1-based, inclusive).
    pub messages: (usize, usize),
    /// The perceptors it concerns (`"*"`: all, including the structure).
    pub perceptors: &'static [&'static str],
    /// Why.
    pub reason: &'static str,
}

impl KnownDeviation {
    fn covers(&self, conn: &str, k: usize, perceptor: &str) -> bool {
        self.conn == conn
            && (self.messages.0..=self.messages.1).contains(&k)
            && self.perceptors.iter().any(|p| *p == "*" || *p == perceptor)
    }
}

/// The robot a connection drives, to tell its own body parts in `See` from others'.
#[derive(Clone, Debug)]
pub struct Own {
    /// Its team name.
    pub team: String,
    /// Its number.
    pub unum: String,
}

/// The worst deviation of one perceptor quantity.
#[derive(Clone, Copy, Debug, Default)]
pub struct Worst {
    /// The largest deviation.
    pub value: f64,
    /// In which message.
    pub message: usize,
    /// Sum of squares and count, for the RMS.
    pub sum_sq: f64,
    /// Values counted.
    pub count: usize,
}

impl Worst {
    fn add(&mut self, deviation: f64, message: usize) {
        let d = deviation.abs();
        if d > self.value {
            self.value = d;
            self.message = message;
        }
        self.sum_sq += d * d;
        self.count += 1;
    }

    /// Root mean square of the deviations.
    pub fn rms(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            (self.sum_sq / self.count as f64).sqrt()
        }
    }
}

/// Everything the comparison of one connection found.
#[derive(Debug, Default)]
pub struct ConnReport {
    /// Messages compared.
    pub messages: usize,
    /// Messages with the same structure (predicates, names, order, number formats, See set).
    pub structure_matches: usize,
    /// Worst deviation per quantity (`HJ deg`, `ACC m/s2`, ...), outside known deviations.
    pub worst: BTreeMap<&'static str, Worst>,
    /// Failures: message, what.
    pub failures: Vec<(usize, String)>,
    /// Differences covered by a known deviation: message, what.
    pub known: Vec<(usize, String)>,
}

/// Compares one connection's messages (ours and the recorded ones, in order).
pub struct Comparer<'a> {
    /// The connection name.
    pub conn: &'a str,
    /// The limits.
    pub tolerances: Tolerances,
    /// The scenario's known deviations.
    pub known: &'a [KnownDeviation],
    /// The robot of this connection.
    pub own: Option<Own>,
    /// Players other than this connection's are left out of the `See` comparison (they are on
    /// the field in the original and gone in ours).
    pub ignore_other_players: bool,
    /// The report so far.
    pub report: ConnReport,
}

/// The half-angle of the view cones, degrees.
const HALF_CONE: f64 = 60.0;
/// How far the two robots' positions may differ: beam noise of up to 0.05 m per axis on each
/// server (0.141 m), both calibration errors (0.005 m per axis each, 0.017 m), two-decimal output.
const POSITION_BUDGET: f64 = 0.18;
/// The same without the beam: own body parts seen from one's own head.
const OWN_BUDGET: f64 = 0.03;
/// Four standard deviations of the difference of two independent noise draws.
fn noise4(sigma: f64) -> f64 {
    4.0 * std::f64::consts::SQRT_2 * sigma
}

/// An angle difference in (-180, 180].
fn wrap_degrees(d: f64) -> f64 {
    (d + 180.0).rem_euclid(360.0) - 180.0
}

/// One object of a `See`: polar coordinates.
#[derive(Clone, Copy, Debug)]
struct Polar {
    d: f64,
    theta: f64,
    phi: f64,
}

fn polar(node: &Node) -> Option<Polar> {
    let v = node.numbers_of("pol");
    (v.len() == 3).then(|| Polar {
        d: v[0],
        theta: v[1],
        phi: v[2],
    })
}

/// A `See` split into objects by key (`F1L`, `B`, `P Test 1 head`), and its lines.
#[derive(Default)]
struct Seen {
    objects: BTreeMap<String, (Polar, bool)>,
    lines: Vec<[Polar; 2]>,
    formats_ok: bool,
}

fn seen(see: &Node, own: Option<&Own>) -> Seen {
    let mut out = Seen {
        formats_ok: numbers_print_as(see, &["f2", "i"]),
        ..Seen::default()
    };
    for object in see.args() {
        match object.name() {
            Some("L") => {
                let ends: Vec<Polar> = object.args().iter().filter_map(polar_of_pol).collect();
                if let [a, b] = ends[..] {
                    out.lines.push([a, b]);
                }
            }
            Some("P") => {
                let team = object.text_of("team").unwrap_or("?").to_string();
                let id = object.text_of("id").unwrap_or("?").to_string();
                let is_own = own.is_some_and(|o| o.team == team && o.unum == id);
                for part in object.args() {
                    if let (Some(name), Some(p)) = (part.name(), polar(part)) {
                        out.objects
                            .insert(format!("P {team} {id} {name}"), (p, is_own));
                    }
                }
            }
            Some(name) => {
                if let Some(p) = polar(object) {
                    out.objects.insert(name.to_string(), (p, false));
                }
            }
            None => {}
        }
    }
    out
}

/// Whether every number below `node` has one of the formats (`f2`: two decimals, `i`: integer).
fn numbers_print_as(node: &Node, formats: &[&str]) -> bool {
    match node {
        Node::Atom(a) => number_format(a).is_none_or(|f| formats.contains(&f.as_str())),
        Node::List(items) => items.iter().all(|n| numbers_print_as(n, formats)),
    }
}

fn polar_of_pol(node: &Node) -> Option<Polar> {
    (node.name() == Some("pol")).then(|| {
        let v = node.numbers();
        Polar {
            d: v.first().copied().unwrap_or(0.0),
            theta: v.get(1).copied().unwrap_or(0.0),
            phi: v.get(2).copied().unwrap_or(0.0),
        }
    })
}

/// How far the angles of an object at distance `d` may differ (horizontal, vertical), degrees.
fn angle_band(d: f64, own: bool) -> (f64, f64) {
    let budget = if own { OWN_BUDGET } else { POSITION_BUDGET };
    let spread = (budget / d.max(0.05)).atan().to_degrees();
    (
        noise4(0.148) + spread + 0.01,
        noise4(0.1225) + spread + 0.01,
    )
}

/// The unit vector of a polar reading in the head frame (head forward is +y, so theta is
/// measured from +y: theta = atan2(y, x) - 90 degrees).
fn direction(p: Polar) -> Vector3<f64> {
    let (t, f) = ((p.theta + 90.0).to_radians(), p.phi.to_radians());
    Vector3::new(f.cos() * t.cos(), f.cos() * t.sin(), f.sin())
}

/// `p` seen after turning the head by `rotation`.
fn rotate(p: Polar, rotation: &Rotation3<f64>) -> Polar {
    let v = rotation * direction(p);
    Polar {
        d: p.d,
        theta: wrap_degrees(v.y.atan2(v.x).to_degrees() - 90.0),
        phi: v.z.clamp(-1.0, 1.0).asin().to_degrees(),
    }
}

/// The rotation that best takes the first vectors of `pairs` onto the second ones (Kabsch); the
/// identity for fewer than two pairs, a turn about the vertical of the view for exactly one.
fn fit_rotation(pairs: &[(Vector3<f64>, Vector3<f64>)]) -> Rotation3<f64> {
    match pairs {
        [] => Rotation3::identity(),
        [(a, b)] => {
            let turn = b.y.atan2(b.x) - a.y.atan2(a.x);
            Rotation3::from_axis_angle(&Vector3::z_axis(), turn)
        }
        _ => {
            let h: Matrix3<f64> = pairs.iter().map(|(a, b)| b * a.transpose()).sum();
            let svd = h.svd(true, true);
            let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
                return Rotation3::identity();
            };
            let mut fix = Matrix3::identity();
            fix[(2, 2)] = (u * v_t).determinant().signum();
            Rotation3::from_matrix_unchecked(u * fix * v_t)
        }
    }
}

fn near_edge(p: Polar, theta_margin: f64, phi_margin: f64) -> bool {
    p.theta.abs() >= HALF_CONE - theta_margin || p.phi.abs() >= HALF_CONE - phi_margin
}

impl Comparer<'_> {
    fn known_reason(&self, k: usize, perceptor: &str) -> Option<&'static str> {
        self.known
            .iter()
            .find(|d| d.covers(self.conn, k, perceptor))
            .map(|d| d.reason)
    }

    /// Records a difference: a failure, or a known deviation.
    fn differ(&mut self, k: usize, perceptor: &str, what: String) {
        match self.known_reason(k, perceptor) {
            Some(reason) => self.report.known.push((k, format!("{what} [{reason}]"))),
            None => self.report.failures.push((k, what)),
        }
    }

    fn deviation(&mut self, k: usize, quantity: &'static str, perceptor: &str, value: f64) {
        if self.known_reason(k, perceptor).is_none() {
            self.report.worst.entry(quantity).or_default().add(value, k);
        }
    }

    /// Compares message `k` (1-based): ours against the recorded one.
    pub fn compare(&mut self, k: usize, ours: &[u8], theirs: &[u8]) {
        self.report.messages += 1;
        let (a, b) = (parse(ours), parse(theirs));
        let (sa, sb) = (message_structure(&a), message_structure(&b));
        let mut same = sa == sb;
        if !same {
            let first = sa
                .iter()
                .zip(&sb)
                .position(|(x, y)| x != y)
                .unwrap_or(sa.len().min(sb.len()));
            let show = |s: &[String]| s.get(first).cloned().unwrap_or_else(|| "(end)".into());
            self.differ(
                k,
                "structure",
                format!(
                    "structure differs at predicate {}: ours {} original {} ({} vs {} predicates)",
                    first + 1,
                    show(&sa),
                    show(&sb),
                    sa.len(),
                    sb.len()
                ),
            );
        }
        let find =
            |nodes: &[Node], name: &str| nodes.iter().find(|n| n.name() == Some(name)).cloned();
        if let (Some(x), Some(y)) = (find(&a, "See"), find(&b, "See")) {
            same &= self.compare_see(k, &x, &y);
        }
        if same {
            self.report.structure_matches += 1;
        }
        self.compare_numbers(k, &a, &b);
    }

    fn compare_numbers(&mut self, k: usize, a: &[Node], b: &[Node]) {
        let t = &self.tolerances;
        let (hj_tol, acc_tol, gyr_tol, settled) = (t.hj_deg, t.acc, t.gyr, t.settled_from);
        let (frp_rel, frp_abs) = (t.frp_rel, t.frp_abs);
        let keyed = |nodes: &[Node], name: &str| -> BTreeMap<String, Node> {
            nodes
                .iter()
                .filter(|n| n.name() == Some(name))
                .map(|n| (n.text_of("n").unwrap_or("").to_string(), n.clone()))
                .collect()
        };
        // GS: game time and play mode.
        let gs = |nodes: &[Node]| nodes.iter().find(|n| n.name() == Some("GS")).cloned();
        if let (Some(x), Some(y)) = (gs(a), gs(b)) {
            let (tx, ty) = (x.numbers_of("t"), y.numbers_of("t"));
            if let (Some(tx), Some(ty)) = (tx.first(), ty.first()) {
                let d = tx - ty;
                self.deviation(k, "GS t (s)", "GS", d);
                if d.abs() > 0.0051 {
                    self.differ(k, "GS", format!("GS t {tx} vs {ty}"));
                }
            }
            let (px, py) = (x.text_of("pm"), y.text_of("pm"));
            if px != py {
                self.differ(k, "GS", format!("play mode {px:?} vs {py:?}"));
            }
        }
        // HJ by joint name.
        let (ha, hb) = (keyed(a, "HJ"), keyed(b, "HJ"));
        for (name, x) in &ha {
            let Some(y) = hb.get(name) else { continue };
            let (vx, vy) = (x.numbers_of("ax"), y.numbers_of("ax"));
            if let (Some(vx), Some(vy)) = (vx.first(), vy.first()) {
                let d = vx - vy;
                self.deviation(k, "HJ (deg)", "HJ", d);
                if d.abs() > hj_tol + 1e-9 {
                    self.differ(k, "HJ", format!("HJ {name} {vx} vs {vy}"));
                }
            }
        }
        // ACC and GYR: per component.
        for (pred, key, quantity, tol) in [
            ("ACC", "a", "ACC (m/s2)", acc_tol),
            ("GYR", "rt", "GYR (deg/s)", gyr_tol),
        ] {
            let (x, y) = (keyed(a, pred), keyed(b, pred));
            let (Some(x), Some(y)) = (x.values().next(), y.values().next()) else {
                continue;
            };
            let (vx, vy) = (x.numbers_of(key), y.numbers_of(key));
            let worst = vx
                .iter()
                .zip(&vy)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            if k >= settled {
                self.deviation(k, quantity, pred, worst);
                if worst > tol + 1e-9 {
                    self.differ(k, pred, format!("{pred} {vx:?} vs {vy:?}"));
                }
            }
        }
        // FRP by foot: the force vector, relative to the recorded one where that is large.
        let (fa, fb) = (keyed(a, "FRP"), keyed(b, "FRP"));
        for (name, x) in &fa {
            let Some(y) = fb.get(name) else { continue };
            let (vx, vy) = (x.numbers_of("f"), y.numbers_of("f"));
            let diff = vx
                .iter()
                .zip(&vy)
                .map(|(p, q)| (p - q) * (p - q))
                .sum::<f64>()
                .sqrt();
            let size = vy.iter().map(|q| q * q).sum::<f64>().sqrt();
            if size >= 10.0 {
                self.deviation(k, "FRP f (fraction, >= 10 N)", "FRP", diff / size);
                if diff > frp_rel * size {
                    self.differ(k, "FRP", format!("FRP {name} f {vx:?} vs {vy:?}"));
                }
            } else {
                self.deviation(k, "FRP f (N, < 10 N)", "FRP", diff);
                if diff > frp_abs {
                    self.differ(k, "FRP", format!("FRP {name} f {vx:?} vs {vy:?}"));
                }
            }
            let (cx, cy) = (x.numbers_of("c"), y.numbers_of("c"));
            let c = cx
                .iter()
                .zip(&cy)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            self.deviation(k, "FRP c (m)", "FRP", c);
        }
    }

    /// The `See` comparison: the same objects but those near a cone edge, values within the noise
    /// bands. Returns whether the sets of objects agree.
    fn compare_see(&mut self, k: usize, ours: &Node, theirs: &Node) -> bool {
        let own = self.own.clone();
        let (x, y) = (seen(ours, own.as_ref()), seen(theirs, own.as_ref()));
        let mut same = x.formats_ok;
        if !x.formats_ok {
            self.differ(
                k,
                "See",
                "a See number not printed with two decimals".into(),
            );
        }
        // The two robots' headings differ by the beam noise: fit the rotation that takes our view
        // of the landmarks (far away, so the position difference hardly matters) onto theirs.
        let pairs: Vec<(Vector3<f64>, Vector3<f64>)> = x
            .objects
            .iter()
            .filter(|(key, _)| key.starts_with('F') || key.starts_with('G'))
            .filter_map(|(key, (p, _))| Some((direction(*p), direction(y.objects.get(key)?.0))))
            .collect();
        let rotation = fit_rotation(&pairs);
        let turned = rotation.angle().to_degrees();
        let yaw_margin = if pairs.len() < 2 { 20.0 } else { turned + 1.0 };
        self.deviation(k, "See view rotation (deg)", "See", turned);
        let ignore_others = self.ignore_other_players;
        let skip = |key: &str, is_own: bool| ignore_others && key.starts_with("P ") && !is_own;
        let mut keys: Vec<&String> = x.objects.keys().chain(y.objects.keys()).collect();
        keys.sort();
        keys.dedup();
        for key in keys {
            match (x.objects.get(key), y.objects.get(key)) {
                (Some((p, own_part)), Some((q, _))) => {
                    if skip(key, *own_part) {
                        continue;
                    }
                    // Own parts move with the own head: no correction for the heading.
                    let p = if *own_part { *p } else { rotate(*p, &rotation) };
                    let (dd, dt, dp) = (p.d - q.d, wrap_degrees(p.theta - q.theta), p.phi - q.phi);
                    self.deviation(k, "See distance (m)", "See", dd);
                    self.deviation(k, "See angles (deg)", "See", dt.abs().max(dp.abs()));
                    let budget = if *own_part {
                        OWN_BUDGET
                    } else {
                        POSITION_BUDGET
                    };
                    let (bt, bp) = angle_band(q.d, *own_part);
                    // With fewer than two landmarks in view the heading cannot be fitted: the
                    // bands then hold the beam's +-10 degrees on each server.
                    let unfitted = if *own_part || pairs.len() >= 2 {
                        0.0
                    } else {
                        20.0
                    };
                    let (bt, bp) = (bt + unfitted, bp + unfitted);
                    // A horizontal angle is ill-defined near the zenith or nadir of the head.
                    let bt = bt / q.phi.to_radians().cos().abs().max(0.2);
                    let bd = budget + noise4(0.000965) * q.d + 0.01;
                    if dd.abs() > bd || dt.abs() > bt || dp.abs() > bp {
                        self.differ(
                            k,
                            "See",
                            format!(
                                "See {key}: ours ({:.2} {:.2} {:.2}) original ({:.2} {:.2} {:.2}) after turning ours by {turned:.2} degrees",
                                p.d, p.theta, p.phi, q.d, q.theta, q.phi
                            ),
                        );
                    }
                }
                (Some((p, own_part)), None) | (None, Some((p, own_part))) => {
                    if skip(key, *own_part) {
                        continue;
                    }
                    let (bt, bp) = angle_band(p.d, *own_part);
                    let margin = if *own_part { bt } else { bt + yaw_margin };
                    let phi_margin = if *own_part { bp } else { bp + yaw_margin };
                    if !near_edge(*p, margin, phi_margin) {
                        same = false;
                        let side = if x.objects.contains_key(key) {
                            "ours"
                        } else {
                            "the original"
                        };
                        self.differ(
                            k,
                            "See",
                            format!(
                                "See {key} only in {side}, at ({:.2} {:.2} {:.2}), not near a cone edge",
                                p.d, p.theta, p.phi
                            ),
                        );
                    }
                }
                (None, None) => {}
            }
        }
        // Lines: clipped at the cone edges, so only their number is compared; a line only one side
        // has must touch the edge zone.
        let edge_lines = |lines: &[[Polar; 2]]| {
            lines
                .iter()
                .filter(|l| l.iter().any(|p| near_edge(*p, yaw_margin + 2.0, 3.0)))
                .count()
        };
        let (nx, ny) = (x.lines.len(), y.lines.len());
        let extra = nx.abs_diff(ny);
        let allowed = if nx > ny {
            edge_lines(&x.lines)
        } else {
            edge_lines(&y.lines)
        };
        if extra > allowed {
            same = false;
            self.differ(k, "See", format!("See lines: ours {nx}, original {ny}"));
        }
        same
    }
}
