//! Which glTF extensions a document may require, and what each means for the bound.
//!
//! A required extension is accepted when ratmotion knows that it changes neither node
//! transforms nor vertex positions (textures, materials, lights, variants, metadata), or when
//! ratmotion reads the geometry it changes: `KHR_mesh_quantization` (integer positions,
//! dequantized), `EXT_mesh_gpu_instancing` (every instance is bounded),
//! `KHR_draco_mesh_compression` and `EXT_meshopt_compression` (boxes from the accessors'
//! `min`/`max`, the compressed bytes kept as they are). Any other required extension is
//! refused, naming it: it might move vertices in a way the bound does not see.

/// Required extensions that change neither node transforms nor vertex positions.
pub const APPEARANCE: &[&str] = &[
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "EXT_texture_webp",
    "EXT_texture_avif",
    "MSFT_texture_dds",
    "KHR_materials_unlit",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_materials_transmission",
    "KHR_materials_ior",
    "KHR_materials_emissive_strength",
    "KHR_materials_specular",
    "KHR_materials_volume",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_iridescence",
    "KHR_materials_anisotropy",
    "KHR_materials_dispersion",
    "KHR_materials_diffuse_transmission",
    "KHR_materials_variants",
    "KHR_lights_punctual",
    "EXT_lights_image_based",
    "KHR_xmp_json_ld",
    "KHR_xmp",
];

/// Required extensions whose geometry ratmotion reads (or bounds from declared boxes).
pub const GEOMETRY: &[&str] = &[
    "KHR_mesh_quantization",
    "EXT_mesh_gpu_instancing",
    "KHR_draco_mesh_compression",
    "EXT_meshopt_compression",
];

/// The first required extension that is not accepted, with its index in `extensionsRequired`.
pub fn unknown_required(required: &[String]) -> Option<(usize, &str)> {
    required
        .iter()
        .enumerate()
        .find(|(_, e)| !APPEARANCE.contains(&e.as_str()) && !GEOMETRY.contains(&e.as_str()))
        .map(|(i, e)| (i, e.as_str()))
}
