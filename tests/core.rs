//! Core library tests: the numbers ERRATA.md lists, computed by the code
//! from the model, and the physical checks of the dynamics.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_3, FRAC_PI_4, PI};

use nalgebra::Vector3;
use pumalab::control::ControllerKind;
use pumalab::dynamics::{dynamics, forward_dynamics, gravity, kinetic_energy, potential_energy};
use pumalab::kinematics::{self, display_from_base, forward, jacobian, Elbow};
use pumalab::model::{JointVector, Model};
use pumalab::scenario::{Scenario, TimingInfo, BUILTIN_SCENARIOS};
use pumalab::sim::rk4;
use pumalab::trajectory::{self, Bound, ViaSpline};
use rand::{Rng, SeedableRng};

fn model() -> Model {
    Model::puma560_planar()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn random_q(rng: &mut impl Rng, m: &Model) -> JointVector {
    JointVector::from_fn(|i, _| rng.random_range(m.links[i].range[0]..m.links[i].range[1]))
}

#[test]
fn forward_kinematics_reproduces_eqs_1_3_2_to_1_3_4_and_1_5_1() {
    let m = model();
    let l = m.lengths();
    let s = l.sum();
    let h = 2f64.sqrt() / 2.0;
    let cases = [
        (Vector3::new(0.0, FRAC_PI_2, 0.0), Vector3::new(s, 0.0, 0.0)),
        (
            Vector3::new(-FRAC_PI_4, FRAC_PI_2, 0.0),
            Vector3::new(h * s, -h * s, -FRAC_PI_4),
        ),
        (
            Vector3::new(-3.0 * FRAC_PI_4, FRAC_PI_2, 0.0),
            Vector3::new(-h * s, -h * s, -3.0 * FRAC_PI_4),
        ),
        (
            Vector3::new(0.0, 0.0, -FRAC_PI_2),
            Vector3::new(l[0] - l[2], -l[1], -PI),
        ),
    ];
    for (q, want) in cases {
        let got = forward(&m, &q);
        assert!(
            (got - want).norm() < 1e-12,
            "F({q:?}) = {got:?}, want {want:?}"
        );
    }
}

#[test]
fn frames_match_eq_1_2_18_and_alpha_matches_the_tool_axis() {
    let m = model();
    let mut rng = rand::rngs::StdRng::seed_from_u64(1);
    let l = m.lengths();
    for _ in 0..100 {
        let q = random_q(&mut rng, &m);
        let f = kinematics::link_frames(&m, &q);
        let (q1, q12, q123) = (q[0], q[0] + q[1], q[0] + q[1] + q[2]);
        // Eq. 1.2.18: the tool point and the first column (s123, -c123).
        let p = f[3].translation.vector;
        assert!(close(
            p.x,
            q1.cos() * l[0] + q12.sin() * l[1] + q123.sin() * l[2],
            1e-12
        ));
        assert!(close(
            p.y,
            q1.sin() * l[0] - q12.cos() * l[1] - q123.cos() * l[2],
            1e-12
        ));
        let x_axis = f[3].rotation * Vector3::x();
        assert!(close(x_axis.x, q123.sin(), 1e-12) && close(x_axis.y, -q123.cos(), 1e-12));
        let alpha = forward(&m, &q).z;
        assert!(close(alpha.sin(), x_axis.y, 1e-12) && close(alpha.cos(), x_axis.x, 1e-12));
    }
}

#[test]
fn planar_chain_equals_the_3d_dh_frames_also_for_a_mirrored_table() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let mut mirrored = model();
    mirrored.dh[1].alpha = -PI; // Table 2: base frame aligned with the display frame
    for m in [model(), mirrored] {
        for _ in 0..100 {
            let q = random_q(&mut rng, &m);
            let c = kinematics::PlanarChain::new(&m, &q);
            let f = kinematics::link_frames(&m, &q);
            for i in 0..4 {
                assert!((c.origin[i] - f[i].translation.vector.xy()).norm() < 1e-12);
                let x = f[i].rotation * Vector3::x();
                assert!((c.x_axis[i] - x.xy()).norm() < 1e-12);
            }
            let j = jacobian(&m, &q);
            let h = 1e-6;
            for k in 0..3 {
                let mut dq = JointVector::zeros();
                dq[k] = h;
                let col = (forward(&m, &(q + dq)) - forward(&m, &(q - dq))) / (2.0 * h);
                assert!((col - j.column(k)).norm() < 1e-8);
            }
        }
    }
}

#[test]
fn jacobian_matches_central_differences() {
    let m = model();
    let mut rng = rand::rngs::StdRng::seed_from_u64(2);
    for _ in 0..200 {
        let q = random_q(&mut rng, &m);
        let j = jacobian(&m, &q);
        let h = 1e-6;
        for k in 0..3 {
            let mut dq = JointVector::zeros();
            dq[k] = h;
            let col = (forward(&m, &(q + dq)) - forward(&m, &(q - dq))) / (2.0 * h);
            assert!((col - j.column(k)).norm() < 1e-8, "column {k} at {q:?}");
        }
        // Jdot qdot against a difference of J along qdot.
        let qd = JointVector::new(0.7, -1.1, 0.4);
        let jd = (jacobian(&m, &(q + qd * h)) - jacobian(&m, &(q - qd * h))) / (2.0 * h) * qd;
        assert!((jd - kinematics::jacobian_dot_qd(&m, &q, &qd)).norm() < 1e-7);
    }
}

#[test]
fn inverse_kinematics_round_trips_both_branches() {
    let m = model();
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    for _ in 0..500 {
        let q = random_q(&mut rng, &m);
        let x = forward(&m, &q);
        let sols = kinematics::inverse_all(&m, &x).expect("reachable");
        assert!(
            sols.iter().any(|(_, s)| (s - q).norm() < 1e-7 || {
                let d = s - q;
                d.iter().all(|v| {
                    (v.rem_euclid(std::f64::consts::TAU) < 1e-7)
                        || (std::f64::consts::TAU - v.rem_euclid(std::f64::consts::TAU)) < 1e-7
                })
            }),
            "q = {q:?} not among {sols:?}"
        );
        for (_, s) in sols {
            let back = forward(&m, &s);
            assert!((back.xy() - x.xy()).norm() < 1e-9);
            assert!(close((back.z - x.z).sin(), 0.0, 1e-9) && (back.z - x.z).cos() > 0.0);
        }
    }
}

#[test]
fn elbow_up_puts_the_elbow_anticlockwise_of_the_shoulder_wrist_line_in_the_display_frame() {
    let m = model();
    let target = kinematics::base_from_display(&Vector3::new(0.8, 0.35, 0.0));
    for (elbow, sign) in [(Elbow::Up, 1.0), (Elbow::Down, -1.0)] {
        let q = kinematics::inverse(&m, &target, elbow).unwrap();
        let p = kinematics::joint_positions(&m, &q)
            .map(|v| display_from_base(&Vector3::new(v.x, v.y, 0.0)).xy());
        let (d, e) = (p[2] - p[0], p[1] - p[0]);
        assert!((d.x * e.y - d.y * e.x) * sign > 0.0, "{elbow:?}");
    }
}

#[test]
fn unreachable_target_names_the_point_and_the_distance() {
    let m = model();
    let far = kinematics::base_from_display(&Vector3::new(1.0, 0.35, 0.0));
    let e = kinematics::inverse(&m, &far, Elbow::Up)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("1.0000 m, 0.3500 m") && e.contains("beyond"),
        "{e}"
    );
}

#[test]
fn singularity_measures_decide_configurations_i_to_iii() {
    let m = model();
    let l = m.lengths();
    // i: J = [[l2, l2, 0], [l1 - l3, -l3, -l3], [1, 1, 1]], det = -l1 l2: regular.
    let i = kinematics::singularity(&m, &Vector3::new(0.0, 0.0, -FRAC_PI_2));
    assert_eq!(i.rank, 3);
    assert!(close(i.det, -l[0] * l[1], 1e-12) && i.condition.is_finite());
    // ii: theta2 = q2 - pi/2 = 0 aligns links 1 and 2: row 2 = sin(0.1) l3 (1,1,1)
    // is parallel to row 3, so J is singular whatever q3 is; the report calls it "close".
    let ii = kinematics::singularity(&m, &Vector3::new(-FRAC_PI_2, FRAC_PI_2, 0.1));
    assert_eq!(ii.rank, 2, "{ii:?}");
    assert!(ii.manipulability < 1e-12 && ii.condition.is_infinite());
    // iii: stretched down, the y row is zero: singular.
    let iii = kinematics::singularity(&m, &Vector3::new(-FRAC_PI_2, FRAC_PI_2, 0.0));
    assert_eq!(iii.rank, 2);
    assert!(iii.sigma_min < 1e-12);
    // Eq. 1.5.15 corrected: J(q_iii) (1,0,0)^T = (l1 + l2 + l3, 0, 1).
    let v = kinematics::unit_rate_velocities(&m, &Vector3::new(-FRAC_PI_2, FRAC_PI_2, 0.0));
    assert!((v[0] - Vector3::new(l.sum(), 0.0, 1.0)).norm() < 1e-12);
    assert!((v[2] - Vector3::new(l[2], 0.0, 1.0)).norm() < 1e-12);
    // i's unit-rate velocities, Eqs. 1.5.4-1.5.6.
    let v = kinematics::unit_rate_velocities(&m, &Vector3::new(0.0, 0.0, -FRAC_PI_2));
    assert!((v[0] - Vector3::new(l[1], l[0] - l[2], 1.0)).norm() < 1e-12);
    assert!((v[1] - Vector3::new(l[1], -l[2], 1.0)).norm() < 1e-12);
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let m = model();
    let mut rng = rand::rngs::StdRng::seed_from_u64(4);
    for _ in 0..500 {
        let q = random_q(&mut rng, &m);
        let mm = dynamics(&m, &q, &JointVector::zeros()).mass;
        assert!((mm - mm.transpose()).norm() < 1e-12);
        assert!(mm.symmetric_eigenvalues().min() > 0.0);
        // Rotor inertias sit on the diagonal: M(3,3) = I3 + m3 r3^2 + rotor3.
        let l3 = &m.links[2];
        assert!(close(
            mm[(2, 2)],
            l3.inertia + l3.mass * l3.com * l3.com + l3.rotor_inertia,
            1e-12
        ));
    }
}

#[test]
fn coriolis_matches_christoffel_symbols_of_m() {
    let m = model();
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    for _ in 0..50 {
        let q = random_q(&mut rng, &m);
        let qd = JointVector::from_fn(|_, _| rng.random_range(-2.0..2.0));
        let h = 1e-6;
        let dm: Vec<_> = (0..3)
            .map(|k| {
                let mut e = JointVector::zeros();
                e[k] = h;
                (dynamics(&m, &(q + e), &qd).mass - dynamics(&m, &(q - e), &qd).mass) / (2.0 * h)
            })
            .collect();
        let c = JointVector::from_fn(|i, _| {
            let mut s = 0.0;
            for j in 0..3 {
                for k in 0..3 {
                    s += 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[j] * qd[k];
                }
            }
            s
        });
        assert!((c - dynamics(&m, &q, &qd).coriolis).norm() < 1e-6);
    }
}

#[test]
fn gravity_equals_the_labs_closed_form() {
    let m = model();
    let mut rng = rand::rngs::StdRng::seed_from_u64(6);
    let g = -m.gravity_mps2; // the lab's code writes g = -9.81
    let (l, k) = (m.lengths(), &m.links);
    for _ in 0..200 {
        let q = random_q(&mut rng, &m);
        let (c1, s12, s123) = (q[0].cos(), (q[0] + q[1]).sin(), (q[0] + q[1] + q[2]).sin());
        let want = Vector3::new(
            g * (k[0].mass * k[0].com * c1
                + k[1].mass * (l[0] * c1 + k[1].com * s12)
                + k[2].mass * (l[0] * c1 + l[1] * s12 + k[2].com * s123)),
            g * (k[1].mass * k[1].com * s12 + k[2].mass * (l[1] * s12 + k[2].com * s123)),
            g * k[2].mass * k[2].com * s123,
        );
        assert!((gravity(&m, &q) - want).norm() < 1e-10, "{q:?}");
        // G = dV/dq.
        let h = 1e-6;
        for i in 0..3 {
            let mut e = JointVector::zeros();
            e[i] = h;
            let dv = (potential_energy(&m, &(q + e)) - potential_energy(&m, &(q - e))) / (2.0 * h);
            assert!(close(dv, want[i], 1e-6));
        }
    }
}

#[test]
fn energy_is_conserved_without_torque_over_10_s_at_1_khz() {
    let m = model();
    let (mut q, mut qd) = (JointVector::new(0.3, 0.2, -0.5), JointVector::zeros());
    let e0 = kinetic_energy(&m, &q, &qd) + potential_energy(&m, &q);
    let mut worst: f64 = 0.0;
    let mut max_ke: f64 = 0.0;
    for _ in 0..10_000 {
        (q, qd) = rk4(&m, &q, &qd, &JointVector::zeros(), 1e-3, None);
        let ke = kinetic_energy(&m, &q, &qd);
        max_ke = max_ke.max(ke);
        worst = worst.max((ke + potential_energy(&m, &q) - e0).abs());
    }
    // Relative to the energy exchanged (the swing's peak kinetic energy).
    assert!(max_ke > 10.0, "the arm should swing: {max_ke}");
    assert!(worst / max_ke < 1e-6, "drift {worst} J of {max_ke} J");
}

#[test]
fn float_controller_holds_the_arm_at_rest() {
    let s = Scenario::load(
        "proj1",
        &[
            "controller=float".into(),
            "duration=2.0".into(),
            "initial.q=[0.3, 0.8, -0.4]".into(),
        ],
    )
    .unwrap();
    let run = s.run();
    let last = run.last().unwrap();
    assert!(
        (last.q - s.q0).norm() < 1e-9 && last.qd.norm() < 1e-9,
        "{:?}",
        last.q
    );
    assert!(
        forward_dynamics(
            &s.model,
            &s.q0,
            &JointVector::zeros(),
            &gravity(&s.model, &s.q0)
        )
        .norm()
            < 1e-12
    );
    // Without it the arm falls.
    let free = Scenario::load(
        "proj1",
        &[
            "controller=none".into(),
            "duration=0.6".into(),
            "initial.q=[0.3, 0.8, -0.4]".into(),
        ],
    )
    .unwrap();
    assert!((free.run().last().unwrap().q - free.q0).norm() > 0.1);
}

#[test]
fn b1_via_spline_coefficients() {
    let pts = [
        Vector3::zeros(),
        Vector3::new(-FRAC_PI_4, FRAC_PI_2, 0.0),
        Vector3::new(-FRAC_PI_2, FRAC_PI_4, 0.0),
    ];
    let s = ViaSpline::new(&[0.0, 2.5, 5.0], &pts);
    let (q1a, q1b) = (s.segments[0][0].a, s.segments[1][0].a);
    assert!(close(q1a[2], -2.0 * PI / 25.0, 1e-12));
    assert!(
        close(q1a[3], 0.05026, 1e-5)
            && close(q1b[3], 0.05026, 1e-5)
            && close(q1a[3], q1b[3], 1e-12)
    );
    assert!(close(q1b[2], -PI / 25.0, 1e-12));
    assert!(close(q1b[1], -PI / 10.0, 1e-12), "via velocity");
    let (q2a, q2b) = (s.segments[0][1].a, s.segments[1][1].a);
    assert!(close(q2a[2], 6.0 * PI / 25.0, 1e-12) && close(q2a[3], -0.20106, 1e-5));
    assert!(close(q2b[2], -3.0 * PI / 25.0, 1e-12) && close(q2b[3], 0.10053, 1e-5));
    assert!(
        close(q2b[0], FRAC_PI_2, 1e-15) && q2b[1] == 0.0,
        "ERRATA: q_b = +pi/2, via velocity 0"
    );
    assert_eq!(s.segments[0][2].a, [0.0; 4]);
    // Continuity at the via point.
    let (a, b) = (s.segments[0][0].eval(2.5), s.segments[1][0].eval(2.5));
    assert!(close(a.0, b.0, 1e-12) && close(a.1, b.1, 1e-12));
}

#[test]
fn rest_to_rest_cubic_example_and_peaks() {
    let lim = (
        JointVector::repeat(FRAC_PI_4),
        JointVector::repeat(FRAC_PI_3),
    );
    let mt = trajectory::cubic_min_time(&Vector3::new(FRAC_PI_2, 0.0, 0.0), &lim.0, &lim.1, 0.0);
    assert!(close(mt.joints[0].tf_vel, 3.0, 1e-12) && close(mt.joints[0].tf_acc, 3.0, 1e-12));
    let c = trajectory::Cubic::new(0.0, 3.0, 0.0, FRAC_PI_2, 0.0, 0.0);
    assert!(
        close(c.eval(1.5).1, FRAC_PI_4, 1e-12),
        "peak velocity 1.5 dq/t_f at t_f/2"
    );
    assert!(close(c.eval(0.0).2, FRAC_PI_3, 1e-12) && close(c.eval(3.0).2, -FRAC_PI_3, 1e-12));
}

#[test]
fn proj1_minimum_time() {
    let m = model();
    let mt = trajectory::cubic_min_time(
        &Vector3::new(0.096, 0.967, -1.061),
        &m.qd_max(),
        &m.qdd_max(),
        0.05,
    );
    assert_eq!(mt.binding_joint, 2);
    assert_eq!(mt.binding, Bound::Acceleration);
    assert!(close(mt.joints[2].tf_vel, 2.03, 0.005) && close(mt.joints[2].tf_acc, 2.47, 0.005));
    assert!(close(mt.tf, 2.59, 0.005) && close(mt.tf, 1.05 * mt.tf_min, 1e-12));
    // The quintic is slower and the trapezoid faster than the cubic.
    let (qd, qdd) = (m.qd_max()[2], m.qdd_max()[2]);
    assert!(trajectory::quintic_min_time(-1.061, qd, qdd) > mt.tf_min);
    assert!(trajectory::trapezoid_min_time(-1.061, qd, qdd) < mt.tf_min);
    // The scenario uses exactly that.
    let s = Scenario::load("proj1", &[]).unwrap();
    match s.timing {
        Some(TimingInfo::Cubic(t)) => assert!(close(t.tf, mt.tf, 1e-12)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn proj3_blend_times() {
    let total = 6.0 * PI;
    let a = 2.0 * PI / 25.0;
    assert!(close(
        trajectory::blend_min_time(total, a),
        300f64.sqrt(),
        1e-12
    ));
    let tb = trajectory::blend_time(total, a, 20.0).unwrap();
    assert!(close(tb, 5.0, 1e-12) && close(a * tb, 2.0 * PI / 5.0, 1e-12));
    assert!(trajectory::blend_time(total, a, 17.0).is_err());
    let s = Scenario::load("proj3", &[]).unwrap();
    let (first, last) = (
        s.trajectory.reference(&s.model, 0.0),
        s.trajectory.reference(&s.model, 20.0),
    );
    assert!((first.x - last.x).norm() < 1e-9, "three whole revolutions");
}

#[test]
fn builtin_scenarios_load_and_circles_start_at_rest_on_the_start_point() {
    for (name, _) in BUILTIN_SCENARIOS {
        let s = Scenario::load(name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(&s.name, name);
        if s.controller == ControllerKind::Nxtrack {
            let x = display_from_base(&forward(&s.model, &s.q0));
            assert!(
                (x - Vector3::new(0.8, 0.35, 0.0)).norm() < 1e-12,
                "{name}: {x:?}"
            );
        }
    }
}

#[test]
fn bad_scenarios_are_refused_with_file_and_key() {
    let cases: &[(&[&str], &str)] = &[
        (&["gains.kp=[1, -2, 3]"], "gains.kp[1]"),
        (&["trajectory.centre=[0.8, 0.35]"], "leaves the workspace"),
        (&["colour=1"], "colour"),
        (&["duration=-1"], "duration"),
        (&["trajectory.timing.tf=15.0"], "t_f,min"),
        (&["servo_rate=0"], "servo_rate"),
        (&["controller=fly"], "fly"),
    ];
    for (sets, want) in cases {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let name = if sets[0].contains("timing.tf") {
            "proj3"
        } else {
            "proj2_tuned"
        };
        let e = Scenario::load(name, &sets).unwrap_err().to_string();
        assert!(e.contains(want) && e.contains(name), "{sets:?}: {e}");
    }
    let e = Scenario::load("proj1", &["trajectory.tf=1.0".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("trajectory.tf") && e.contains("below"), "{e}");
    let e = Scenario::load("nope", &[]).unwrap_err().to_string();
    assert!(e.contains("proj2_tuned"), "{e}");
}

#[test]
fn set_overrides_work_as_the_recorder_documents() {
    let s = Scenario::load(
        "proj2_tuned",
        &[
            "controller=none".into(),
            "duration=0.6".into(),
            "initial.q=[0.0,0.0,-1.57]".into(),
            "gains.kp=[800,600,200]".into(),
        ],
    )
    .unwrap();
    assert_eq!(s.controller, ControllerKind::None);
    assert_eq!(s.duration_s, 0.6);
    assert_eq!(s.q0, Vector3::new(0.0, 0.0, -1.57));
    assert_eq!(s.gains.kp, Vector3::new(800.0, 600.0, 200.0));
    assert_eq!(s.ticks(), 601);
    // One value for all joints, bare or in a list.
    for v in ["gains.kp=1e3", "gains.kp=[1e3]"] {
        let s = Scenario::load("proj2_tuned", &[v.into()]).unwrap();
        assert_eq!(s.gains.kp, Vector3::repeat(1e3), "{v}");
    }
    let e = Scenario::load("proj2_tuned", &["gains.kp=\"high\"".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("kp") && e.contains("number"), "{e}");
}

fn max_err(s: &Scenario) -> f64 {
    s.run()
        .iter()
        .map(|x| (x.reference.q - x.q).amax())
        .fold(0.0, f64::max)
}

#[test]
fn set_point_controllers_pd_converges_and_p_alone_keeps_swinging() {
    let sets = |c: &str| {
        vec![
            format!("controller={c}"),
            "duration=3.0".into(),
            "initial.q=[0.2, 0.9, -0.3]".into(),
            "trajectory={kind = \"hold\", q = [0.0, 1.0, 0.0]}".into(),
            "gains.kp=[400, 300, 50]".into(),
            "gains.kv=[60, 40, 5]".into(),
        ]
    };
    let pd = Scenario::load("proj1", &sets("jgoto")).unwrap();
    let last = *pd.run().last().unwrap();
    assert!(
        (last.q - Vector3::new(0.0, 1.0, 0.0)).amax() < 1e-3 && last.qd.amax() < 1e-2,
        "jgoto: {:?}",
        last.q
    );
    let p = Scenario::load("proj1", &sets("njgoto")).unwrap();
    let run = p.run();
    let late = &run[run.len() / 2..];
    let spread = late
        .iter()
        .map(|x| (x.q - Vector3::new(0.0, 1.0, 0.0)).amax())
        .fold(0.0, f64::max);
    assert!(
        spread > 0.05,
        "P + G alone has no damping: the error should persist, got {spread}"
    );
}

#[test]
fn computed_torque_tracks_better_than_pd_on_proj1() {
    let pd = Scenario::load(
        "proj1",
        &[
            "duration=3.0".into(),
            "gains.kp=[400, 400, 400]".into(),
            "gains.kv=[40, 40, 40]".into(),
        ],
    )
    .unwrap();
    let ct = Scenario::load(
        "proj1",
        &[
            "duration=3.0".into(),
            "controller=jtrack".into(),
            "gains.kp=[400, 400, 400]".into(),
            "gains.kv=[40, 40, 40]".into(),
        ],
    )
    .unwrap();
    let (e_pd, e_ct) = (max_err(&pd), max_err(&ct));
    // The torque is held over each 1 ms servo period, so even computed torque
    // lags the accelerating reference a little.
    assert!(
        e_ct < 2e-5 && e_pd > 100.0 * e_ct,
        "computed torque {e_ct} vs PD {e_pd}"
    );
}

#[test]
fn operational_controllers_follow_the_circle() {
    for c in ["nxtrack", "xtrack"] {
        let s = Scenario::load(
            "proj3",
            &[
                format!("controller={c}"),
                "gains.kp=[2500, 2500, 2500]".into(),
                "gains.kv=[100, 100, 100]".into(),
                "duration=12.0".into(),
            ],
        )
        .unwrap();
        let worst = s
            .run()
            .iter()
            .map(|x| (x.reference.x.xy() - x.x.xy()).norm())
            .fold(0.0, f64::max);
        let limit = if c == "xtrack" { 1e-4 } else { 0.05 };
        assert!(worst < limit, "{c}: worst position error {worst} m");
    }
}
