//! Scene description: TOML scene files in millimetres, meshes, materials, lights, camera.
