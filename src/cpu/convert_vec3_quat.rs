//! Twin of `shaders/convert_vec3_quat.comp`: [`rep::convert`](super::rep::f64::convert)
//! on one vec3 element into one quat element.
super::rep::convert_twin!("The twin of `convert_vec3_quat` in this precision.");
