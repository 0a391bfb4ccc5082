//! Wedge certificates: a proof, checked in exact arithmetic, that no contact mode of a frictional
//! pushing problem has a solution (`grasplab_sim::frictional::WedgeCertificate`).

use grasplab_sim::friction::Support;
use grasplab_sim::frictional::{Blocked, Cover, FingerContact, FrictionalSolver, WedgeCertificate};
use grasplab_sim::geometry::{Twist, Vec2, cross, perp};
use grasplab_sim::shape::Shape;

/// A contact at boundary `point` with inward normal `normal` (world frame), the fingertip moving at
/// `surface`; moments about the world origin (the centre of friction).
fn contact(id: usize, point: Vec2, normal: Vec2, surface: Vec2, mu: f64) -> FingerContact {
    let t = perp(normal);
    FingerContact {
        id,
        normal: Twist::new(normal.x, normal.y, cross(point, normal)),
        tangent: Twist::new(t.x, t.y, cross(point, t)),
        normal_speed: normal.dot(&surface),
        tangent_speed: t.dot(&surface),
        mu,
    }
}

/// Four feet of weights 0.4 / 0.3 / 0.2 / 0.1 at (±6, ±5) mm about their centre of friction.
fn four_feet() -> Support {
    let mut feet = vec![(Vec2::new(0.006, 0.005), 0.4), (Vec2::new(-0.006, 0.005), 0.3)];
    feet.extend([(Vec2::new(-0.006, -0.005), 0.2), (Vec2::new(0.006, -0.005), 0.1)]);
    Support::points(&Shape::disc(0.01).unwrap(), &feet).unwrap()
}

/// Two fingers closing horizontally on a disc of radius 10 mm, touching it above its centre with
/// normals `beta` below the horizontal.
fn pinch(beta: f64, mu: f64) -> [FingerContact; 2] {
    let r = 0.01;
    let na = Vec2::new(beta.cos(), -beta.sin());
    let nb = Vec2::new(-beta.cos(), -beta.sin());
    [contact(0, -na * r, na, Vec2::new(1e-3, 0.0), mu), contact(1, -nb * r, nb, Vec2::new(-1e-3, 0.0), mu)]
}

#[test]
fn a_two_finger_wedge_of_a_disc_on_feet_is_proved_by_a_certificate_the_checker_accepts() {
    // Normals 0.05 rad inside the self-locking angle atan(mu_c): the segment between the contacts lies
    // in both friction cones.
    let support = four_feet();
    for mu in [0.3f64, 0.5] {
        let contacts = pinch(mu.atan() - 0.05, mu);
        let certificate = WedgeCertificate::prove(&contacts, &support, 0.3).expect("a certificate");
        assert!(certificate.check(&contacts, &support, 0.3));
        assert_eq!(certificate.proofs.len(), 16 * 5, "every mode of two frictional contacts, with each pivot");
        let mut solver = FrictionalSolver::new();
        assert_eq!(solver.solve(&contacts, &support, 0.3).unwrap_err(), Blocked::Wedged);
        assert_eq!((solver.certified, solver.unproved), (1, 0));
    }
}

/// The first dual twist of a cover, for tampering.
fn first_dual(cover: &mut Cover) -> Option<&mut Cover> {
    match cover {
        Cover::Dual(..) => Some(cover),
        Cover::Empty | Cover::Turn(..) => None,
        Cover::Split(_, a, b) => first_dual(a).or_else(move || first_dual(b)),
    }
}

#[test]
fn a_tampered_certificate_is_rejected() {
    let support = four_feet();
    let contacts = pinch(0.5f64.atan() - 0.05, 0.5);
    let certificate = WedgeCertificate::prove(&contacts, &support, 0.3).unwrap();
    let duals: Vec<usize> =
        (0..certificate.proofs.len()).filter(|&i| !matches!(certificate.proofs[i].cover, Cover::Empty)).collect();
    assert!(!duals.is_empty());
    for &i in &duals {
        // A dual twist turned around proves nothing.
        let mut tampered = certificate.clone();
        let Some(Cover::Dual(y, a)) = first_dual(&mut tampered.proofs[i].cover) else { unreachable!() };
        (*y, *a) = (-*y, -*a);
        assert!(!tampered.check(&contacts, &support, 0.3), "mode {i}");
        // Nor does a mode with a solution-free cone claimed empty without splitting.
        let mut tampered = certificate.clone();
        tampered.proofs[i].cover = Cover::Empty;
        assert!(!tampered.check(&contacts, &support, 0.3), "mode {i} claimed empty");
    }
    // A missing mode, or the certificate of another problem.
    let mut tampered = certificate.clone();
    tampered.proofs.pop();
    assert!(!tampered.check(&contacts, &support, 0.3));
    let other = pinch(0.5f64.atan() + 0.05, 0.5);
    assert!(!certificate.check(&other, &support, 0.3), "beyond the self-locking angle the disc squeezes out");
    assert!(certificate.check(&contacts, &support, 0.3));
}

#[test]
fn beyond_the_self_locking_angle_no_certificate_is_built() {
    // The disc on feet squeezes out (both contacts sliding): a solution exists, so no proof may.
    let support = four_feet();
    for mu in [0.3f64, 0.5] {
        let contacts = pinch(mu.atan() + 0.05, mu);
        assert!(WedgeCertificate::prove(&contacts, &support, 0.3).is_none());
        assert!(FrictionalSolver::new().solve(&contacts, &support, 0.3).is_ok());
    }
}

/// Whether a cover uses the rotation about a contact point anywhere.
fn turns(cover: &Cover) -> bool {
    match cover {
        Cover::Turn(..) => true,
        Cover::Split(_, a, b) => turns(a) || turns(b),
        _ => false,
    }
}

#[test]
fn a_two_finger_wedge_of_a_uniform_disc_is_proved_with_rotations_about_its_contacts() {
    // Under uniform pressure a sticking contact admits the disc turning about the contact point,
    // where no constant dual twist's velocity field opposes the motion's near that point: those
    // pieces are proved by the floor's moment about the contact (`Cover::Turn`).
    let disc = Support::uniform(&Shape::disc(0.01).unwrap());
    for (mu, inside) in [(0.2f64, 0.05), (0.3, 0.05), (0.5, 0.2)] {
        let contacts = pinch(mu.atan() - inside, mu);
        let certificate = WedgeCertificate::prove(&contacts, &disc, 0.0).expect("a certificate");
        assert!(certificate.check(&contacts, &disc, 0.0));
        assert!(certificate.proofs.iter().any(|p| turns(&p.cover)), "mu {mu}");
    }
}
