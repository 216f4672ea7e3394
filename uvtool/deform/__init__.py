"""Handle-based surface deformation: linear (Laplacian, bi-Laplacian, gradient editing) and
nonlinear (ARAP, discrete shells) methods, handle specifications, the file-level job."""
