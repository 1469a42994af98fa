//! Twin of `shaders/convert_mat3_quat.comp`: [`rep::convert`](super::rep::f64::convert)
//! on one mat3 element into one quat element.
super::rep::convert_twin!("The twin of `convert_mat3_quat` in this precision.");
