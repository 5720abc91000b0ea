//! A short soak (issue 15, part 11): random-control episodes end by a fall or the time limit, never
//! by a non-finite value, an error or a panic, and the same seed gives the same counts.

mod common;

use gait_env::soak::soak;

#[test]
fn a_short_soak_is_clean_and_deterministic() {
    let spec = common::spec_with(|c| c.episode.random_start = true);
    let mut seen = Vec::new();
    let a = soak(spec.clone(), 4, 11, |e, r| seen.push((e, r.episodes)));
    assert_eq!(seen, vec![(0, 1), (1, 2), (2, 3), (3, 4)]);
    assert_eq!(a.episodes, 4);
    assert!(a.steps >= 4);
    assert_eq!(a.falls + a.truncations + a.non_finite_states, 4, "{a:?}");
    assert!(a.clean(), "{a:?}");
    assert_eq!(soak(spec, 4, 11, |_, _| {}), a);
}
