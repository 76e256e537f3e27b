//! The messages of the errors, word for word: the no_std build writes `NoInstance`'s without
//! `format!`, and the CLI, the C API and the Python binding show these texts.

use slung_runtime::{ControlError, Law, ParamError, Shaping};

#[test]
fn no_instance_names_the_shaping_set_when_there_is_one() {
    let with = ParamError::NoInstance {
        system: "quad2d",
        law: Law::Bounded,
        shaping: Some(Shaping::C5),
    };
    assert_eq!(
        with.to_string(),
        "`quad2d` has no instance for law `bounded` with shaping set `c5`: add it to the \
         system's lists in derivations/ and run `cargo regen`"
    );
    let without = ParamError::NoInstance {
        system: "quad3d",
        law: Law::Linear,
        shaping: None,
    };
    assert_eq!(
        without.to_string(),
        "`quad3d` has no instance for law `linear`: add it to the system's lists in \
         derivations/ and run `cargo regen`"
    );
}

#[test]
fn the_other_messages_are_unchanged() {
    let invalid = ParamError::Invalid {
        name: "m",
        value: -1.0,
        requirement: "must be positive",
    };
    assert_eq!(
        invalid.to_string(),
        "invalid parameter `m` = -1: must be positive"
    );
    let singular = ControlError::SingularForce {
        field: "U_l",
        norm: 1e-12,
        threshold: 1e-9,
    };
    assert_eq!(
        singular.to_string(),
        "‖U_l‖ = 1e-12 is below 1e-9: free fall, r* is undefined (§3.3)"
    );
    // Still a std error with the default features (`core::error::Error` is the same trait).
    let boxed: Box<dyn std::error::Error> = Box::new(singular);
    assert!(boxed.source().is_none());
}
