//! Twin of `shaders/convert_quat_quat.comp`: [`rep::convert`](super::rep::f64::convert)
//! on one quat element into one quat element.
super::rep::convert_twin!("The twin of `convert_quat_quat` in this precision.");
