"""Nonlinear deformation energies shared by shape interpolation and deformation."""

from .shell import (ShellTargets, ShellTopology, minimize_shell, shell_energy, shell_quantities,
                    shell_residuals, shell_topology)

__all__ = ["ShellTargets", "ShellTopology", "minimize_shell", "shell_energy", "shell_quantities",
           "shell_residuals", "shell_topology"]
