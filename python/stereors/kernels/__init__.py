"""Thin Python fronts of the Rust pixel kernels, and the input rules they share.

Each function validates its arguments (naming the argument in TypeError / ValueError), takes a
contiguous view of the arrays without copying where it can, and runs its kernel with the GIL
released. Units: pixels for disparity and image coordinates, metres for depth and baseline.

Modules: :mod:`.depth` (disparity to depth, reprojection), :mod:`.edges` (Sobel edges),
:mod:`.grid` (edge depth, grid reduction), :mod:`.smoothing` (bilateral, WLS),
:mod:`.subpixel` (sub-pixel refinement), :mod:`.validate` (the input rules). The public
functions are also at the top of the package (``stereors.disparity_to_depth``, ...). This
file imports none of them, so that the lowest layers (``stereors.rig``) can use the input
rules without loading every kernel.
"""
