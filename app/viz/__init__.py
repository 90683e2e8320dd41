"""Looking at runs: plots, the MeshCat replay and the MuJoCo video."""
