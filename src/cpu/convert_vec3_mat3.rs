//! Twin of `shaders/convert_vec3_mat3.comp`: [`rep::convert`](super::rep::f64::convert)
//! on one vec3 element into one mat3 element.
super::rep::convert_twin!("The twin of `convert_vec3_mat3` in this precision.");
