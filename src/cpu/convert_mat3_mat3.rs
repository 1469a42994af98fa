//! Twin of `shaders/convert_mat3_mat3.comp`: [`rep::convert`](super::rep::f64::convert)
//! on one mat3 element into one mat3 element.
super::rep::convert_twin!("The twin of `convert_mat3_mat3` in this precision.");
