//! Compile-fail tests of the split between the stages: V2X data must not be able to reach the
//! AEB (stage 2), and that is a property of the types, so the proof is code that must not
//! compile. Each case under `ui/` has its expected compiler error committed beside it; a case
//! that compiles, or fails for another reason, fails this test.
//!
//! After a deliberate change of a message (or of the compiler), regenerate the `.stderr` files
//! with `TRYBUILD=overwrite cargo test -p controller --test ui` and review the diff.

#[test]
fn v2x_data_cannot_reach_the_aeb() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
