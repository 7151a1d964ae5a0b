"""The columns of the tables the kernels read: one name per column, shared by the code that
packs a table (lights.py, material.py, texture.py, pipeline/) and the kernels that read it.

A table is a plain 2-D float64 (or int64) array, one row per light, material, texture...;
``table[k, L_RADIANCE + 1]`` is the green radiance of light k. A vector of three columns is
named by its first. Plain numbers, no numba: importing this module costs nothing.
"""

# LightArrays.table (L, LIGHT_COLUMNS) float64: one row per emitter (an area light is one per sample)
L_KIND = 0              # POSITIONAL or DIRECTIONAL
L_POSITION = 1          # 3 columns
L_AXIS = 4              # 3: spot or anisotropic axis, a directional light's travel direction (0: none)
L_RADIANCE = 7          # 3: colour * intensity (an area light's share)
L_ATTENUATION = 10      # 3: constant, linear, quadratic: F_a(d) = 1 / (c + l d + q d^2)
L_COS_CUTOFF = 13       # cosine of the cone's half-angle (NO_CONE: no cone)
L_EXPONENT = 14         # concentration: S = max(0, -L.D)^exponent
L_COS_INNER = 15        # cosine of a spot's inner_cutoff: S *= t^2, t = (cos - cos_cutoff) / (cos_inner - cos_cutoff)
                        # clamped to [0, 1] (glTF's smooth edge); equal to L_COS_CUTOFF: a hard edge
L_RANGE = 16            # glTF's range: nothing at d >= range, F_a times (1 - (d/range)^4)^2 before; NO_RANGE: none
LIGHT_COLUMNS = 17
POSITIONAL, DIRECTIONAL = 0, 1
NO_CONE = -2.0          # a cos_cutoff that no cosine is below
NO_RANGE = float("inf")  # a range no distance reaches

# Material.packed() rows (M, MATERIAL_COLUMNS) float64
M_AMBIENT = 0           # 3: p_a
M_DIFFUSE = 3           # 3: p_d
M_SPECULAR = 6          # 3: p_s
M_EMISSION = 9          # 3
M_SHININESS = 12        # n
M_OPACITY = 13          # t
M_ALPHA_MODE = 14       # ALPHA_BLEND, ALPHA_OPAQUE or ALPHA_MASK
M_ALPHA_CUTOFF = 15
MATERIAL_COLUMNS = 16
ALPHA_BLEND, ALPHA_OPAQUE, ALPHA_MASK = 0, 1, 2

# Geometry.maps (M, MAP_COLUMNS) int64: per material, the texture ids of its maps (-1: none)
MAP_DIFFUSE = 0         # modulates p_a and p_d; its alpha is opacity
MAP_SPECULAR = 1        # modulates p_s
MAP_EMISSION = 2        # modulates the emission
MAP_OPACITY = 3         # its first channel modulates the opacity
MAP_VERTEX_COLORS = 4   # 1 if the mesh's vertex colours modulate p_a and p_d
MAP_SLOTS = 4           # the four maps come first, in this order
MAP_COLUMNS = 5

# TexelPack.info (T, TEXTURE_COLUMNS) int64 and TexelPack.levels (L, LEVEL_COLUMNS) int64
T_FIRST_LEVEL = 0       # row of its level 0 in ``levels``
T_LEVEL_COUNT = 1
T_FILTER = 2            # NEAREST, BILINEAR or TRILINEAR
T_WRAP = 3              # REPEAT, CLAMP or MIRROR
T_HAS_ALPHA = 4         # 0: alpha is 1 everywhere, never read
TEXTURE_COLUMNS = 5
LV_OFFSET = 0           # index of the level's first texel (its red) in the array of its storage
LV_HEIGHT = 1
LV_WIDTH = 2
LV_STORAGE = 3          # STORED_FLOAT (values in ``floats``), STORED_BYTE (``bytes8``), STORED_WORD (``words16``)
LV_COLOUR_TABLE = 4     # codes: index in ``tables`` of the value of colour code 0 (-1: values)
LV_ALPHA_TABLE = 5      # codes: of alpha code 0
LEVEL_COLUMNS = 6
STORED_FLOAT, STORED_BYTE, STORED_WORD = 0, 1, 2
NEAREST, BILINEAR, TRILINEAR = 0, 1, 2
REPEAT, CLAMP, MIRROR = 0, 1, 2

# Lit-point tables (N, LIT_COLUMNS) float64: what flat shading reads per face and Gouraud per vertex
LIT_DIFFUSE = 0         # 3: p_d * sum F S I max(0, N.L), the side the normal faces
LIT_SPECULAR = 3        # 3: p_s * sum F S I spec
LIT_BACK = 6            # the same 6 columns for the other side (two-sided lighting)
LIT_COLUMNS = 12

# Halo volumes, per material (M, HALO_COLUMNS) float64, and light glows (L, GLOW_COLUMNS) float64
H_COLOR = 0             # 3
H_DENSITY = 3           # 0: the material is not a halo volume
HALO_COLUMNS = 4
G_POSITION = 0          # 3: the light's position
G_RADIUS = 3
G_COLOR = 4             # 3: glow colour * intensity
G_DEPTH = 7             # the light's view depth
GLOW_COLUMNS = 8

# Shadow maps (kernels/shadows.py, pipeline/shadows.py): Shadows.frames (N, FRAME_COLUMNS) float64,
# one row per map (a directional or spot light's one, a point light's one or six cube faces)
SF_VIEW = 0             # 12: rows 0, 1, 2 of the light's view_from_world (3 x 4, row by row)
SF_ORTHO = 12           # 1: orthographic (a directional light), 0: perspective
SF_U = 13               # 2: (su, u0): texel column u = x_view * su + u0 (perspective: x_view / depth * su + u0)
SF_V = 15               # 2: (sv, v0): texel row v likewise from y_view (texel centres at whole numbers)
SF_STEP = 17            # 2: a texel's world size along u and v (perspective: per unit of depth)
SF_SIZE = 19            # texels per side (0: an empty cube face: nothing casts there)
SF_OFFSET = 20          # its first texel in Shadows.depth
SF_TEXEL = 21           # the larger of the two steps
SF_BIAS = 22            # the light's shadow_bias, in texels
SF_NEARER = 23          # the bias as used: orthographic, bias * texel; perspective, 1 / (1 - bias * texel)
SF_FILTER = 24          # the PCF radius r, in texels
SF_BLOCKS = 25          # summary blocks per side
SF_BLOCK_OFFSET = 26    # its first row in Shadows.blocks
SF_CUBE = 27            # 1 on the first of six cube faces (+X, -X, +Y, -Y, +Z, -Z), chosen by major axis
SF_EYE = 28             # 3: the light's position (the cube's centre)
FRAME_COLUMNS = 31
# Shadows.blocks (blocks, BLOCK_COLUMNS) float64: a summary of each SHADOW_BLOCK x SHADOW_BLOCK block of a map
SHADOW_BLOCK = 16       # texels per side (a tile of kernels/raster.py holds 4 x 4 of them)
B_PLANE = 0             # 3: depth at the block's first texel, its change per texel along u and v (+inf: empty)
B_BELOW = 3             # the least of (depth - plane) over the block's texels that something covers
B_ABOVE = 4             # the greatest (+inf if a texel is empty)
B_LAYER = 5             # the nearest transparent layer in the block (+inf: none)
BLOCK_COLUMNS = 6

# Shading and reflection models, as the kernels number them
FLAT, GOURAUD, PHONG_SHADING = 0, 1, 2
LAMBERT, PHONG, BLINN_PHONG = 0, 1, 2
SHADING_MODELS = {"flat": FLAT, "gouraud": GOURAUD, "phong": PHONG_SHADING}
REFLECTION_MODELS = {"lambert": LAMBERT, "phong": PHONG, "blinn-phong": BLINN_PHONG}
