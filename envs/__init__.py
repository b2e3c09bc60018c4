"""MuJoCo model generation, execution, gymnasium environments, rendering and video."""
