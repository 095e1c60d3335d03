/* SPDX-License-Identifier: Apache-2.0 */
/*
 * cpc.h - the public C API of libcpc.
 *
 * libcpc paints compound Poisson cascade (CPC) multifractal textures directly on
 * triangle meshes: multipliers W (E[W] = 1) are scattered over the surface at
 * scales r with density 1/r^3 between l and L, each one multiplying the texture
 * on the geodesic ball of radius r around its centre, weighted by a pattern
 * f(d/r).  The texture is Q = exp(ln Q) per vertex; no UV mapping is needed.
 *
 * Conventions
 *  - Names are cpc_<object>_<verb>[_<what>]: the object is the handle or
 *    struct the call acts on or, for a creator, the one it makes
 *    (cpc_field_synthesize makes a field, cpc_image_bake an image); getters
 *    say get.  The library-wide cpc_version_*, cpc_result_* and the error
 *    strings (cpc_last_error, cpc_context_last_error) are the exceptions.
 *  - Arguments come in one order: the context (when the call takes one), the
 *    object (for a creator: what it is made from), its inputs and options,
 *    then the outputs (a caller buffer followed by its capacity).
 *  - A call takes the context when it makes a handle from outside data
 *    (arrays, files, bytes, built-in shapes) or runs work on the context's
 *    engine or threads (synthesis, atlases, bakes): its failures are recorded
 *    there.  Calls on an existing handle, including creators that derive one
 *    handle from another (blocks, displaced fields, fields from sums), take
 *    none: the handle holds what they need.
 *  - The header is grouped by object: context, devices, meshes, parameters,
 *    fields, atlases, images, fitting; the experimental calls (shares, blocks,
 *    packing) close it, marked as such.
 *  - Every function returns a cpc_result; CPC_SUCCESS (0) is success.  Output
 *    arguments are written only on success.
 *  - Handles are opaque.  Every *_create has a *_destroy taking a pointer to
 *    the handle; it releases the object and sets the handle to NULL.
 *    Destroying a NULL handle is a no-op returning CPC_SUCCESS.
 *  - Structs that may grow open with `size_t size`, and grow at their end only.
 *    Fill every one, input or output, with its *_init function first (which
 *    sets size = sizeof the struct as the library declares it); the library
 *    reads only the fields your size covers and uses defaults for the rest,
 *    and writes no further.  An _init writes the whole struct: before 1.0, a
 *    program built with an older header is rebuilt against a newer library.
 *  - Pointers passed in are borrowed for the duration of the call unless a
 *    function says otherwise; arrays are copied.
 *  - The library never prints.  The message of the last failure is kept per
 *    context and per thread (cpc_context_last_error) and can also be delivered
 *    to an error callback.
 *  - Thread safety: distinct handles may be used from distinct threads freely.
 *    A cpc_mesh, cpc_field, cpc_atlas and cpc_image are immutable after
 *    creation and may be read from many threads at once (writing files from
 *    them included).  A cpc_context may be shared by threads; calls that
 *    synthesise or bake texels on the same context are serialised internally.
 */
#ifndef CPC_H
#define CPC_H

#include <stddef.h>
#include <stdint.h>

#if defined(_WIN32)
#  if defined(CPC_BUILDING_LIBRARY)
#    define CPC_API __declspec(dllexport)
#  else
#    define CPC_API __declspec(dllimport)
#  endif
#elif defined(__GNUC__)
#  define CPC_API __attribute__((visibility("default")))
#else
#  define CPC_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------- versions */

/* CPC_VERSION_MAJOR, _MINOR and _PATCH, generated from the build's version. */
#include "cpc_version.h"
/* major * 10000 + minor * 100 + patch */
#define CPC_VERSION_NUMBER \
    (CPC_VERSION_MAJOR * 10000 + CPC_VERSION_MINOR * 100 + CPC_VERSION_PATCH)

/* The version of the library actually linked; compare with CPC_VERSION_NUMBER
 * to detect a header/library mismatch.  Thread safe. */
CPC_API unsigned cpc_version_number(void);

/* "major.minor.patch"; a static string, never free it.  Thread safe. */
CPC_API const char* cpc_version_string(void);

/* ----------------------------------------------------------------- results */

/* Fixed-size so the ABI does not depend on the compiler's enum size. */
typedef int32_t cpc_result;

/* Codes are explicit and append-only: a released value never changes. */
#define CPC_SUCCESS                 0
#define CPC_ERROR_NULL_ARGUMENT     1  /* a required pointer or handle is NULL */
#define CPC_ERROR_STRUCT_SIZE       2  /* a struct's size field is too small or absurd */
#define CPC_ERROR_INVALID_PARAMETER 3  /* a parameter is out of range (message names it) */
#define CPC_ERROR_EMPTY_MESH        4  /* no vertices or no triangles */
#define CPC_ERROR_NONFINITE_VALUE   5  /* NaN or infinity in positions or UVs */
#define CPC_ERROR_INDEX_OUT_OF_RANGE 6 /* a triangle names a vertex that does not exist */
#define CPC_ERROR_FILE_NOT_FOUND    7
#define CPC_ERROR_FILE_READ         8  /* the file exists but cannot be read */
#define CPC_ERROR_FILE_FORMAT       9  /* unknown extension or malformed content */
#define CPC_ERROR_FILE_WRITE        10 /* output could not be written (nothing is left behind) */
#define CPC_ERROR_OUT_OF_MEMORY     11
#define CPC_ERROR_CANCELLED         12 /* the progress callback asked to stop */
#define CPC_ERROR_UNSUPPORTED       13 /* a valid request this build or device cannot serve */
#define CPC_ERROR_BUFFER_TOO_SMALL  14 /* a caller buffer holds fewer elements than needed */
#define CPC_ERROR_TOO_MUCH_WORK     15 /* the expected work or memory exceeds a limit (message: both) */
#define CPC_ERROR_NO_DEVICE         16 /* no OpenCL platform or device matches the request */
#define CPC_ERROR_DEVICE            17 /* an OpenCL call or program build failed */
#define CPC_ERROR_INTERNAL          18 /* a bug: please report it */

/* The code's name ("CPC_ERROR_EMPTY_MESH") and a one-line description.  Static
 * strings, never NULL: an unknown code gives "CPC_ERROR_UNKNOWN" and
 * "unknown result code".  Thread safe. */
CPC_API const char* cpc_result_name(cpc_result result);
CPC_API const char* cpc_result_message(cpc_result result);

/* ---------------------------------------------------------------- handles */

typedef struct cpc_context_s* cpc_context; /* engine choice, threads, errors */
typedef struct cpc_mesh_s*    cpc_mesh;    /* a validated, flattened mesh */
typedef struct cpc_field_s*   cpc_field;   /* a synthesised texture on a mesh */

/* The mesh's uvs, or generated charts, and which texel shows which surface
 * point at a resolution.  Immutable once made; thread safe to read. */
typedef struct cpc_atlas_s* cpc_atlas;

/* A texture baked into an atlas's texels. */
typedef struct cpc_image_s* cpc_image;

/* ---------------------------------------------------------------- context */

typedef enum cpc_engine_kind {
    CPC_ENGINE_AUTO = 0,      /* OpenCL on a GPU if any, else on the CPU device, else the
                                 reference engine (cpc_context_describe says which, and why) */
    CPC_ENGINE_REFERENCE = 1, /* the threaded CPU reference engine */
    CPC_ENGINE_OPENCL = 2     /* OpenCL on device_index (or the automatic choice); fails with
                                 CPC_ERROR_NO_DEVICE rather than falling back */
} cpc_engine_kind;

/* Receives each failure's code and message (the message is valid during the
 * call only).  Called on the thread that made the failing call. */
typedef void (*cpc_error_callback)(void* user, cpc_result result, const char* message);

typedef struct cpc_context_options {
    size_t size;                       /* sizeof(cpc_context_options): set by cpc_context_options_init */
    int32_t engine;                    /* cpc_engine_kind; default CPC_ENGINE_AUTO */
    int32_t threads;                   /* worker threads; 0 = all hardware threads */
    cpc_error_callback error_callback; /* optional; default NULL */
    void* error_user;                  /* passed to error_callback; borrowed */
    int32_t device_index;              /* OpenCL device (cpc_device_get_info order); -1 = automatic.
                                          An index with no device is refused (CPC_ERROR_NO_DEVICE)
                                          under AUTO as under OPENCL; REFERENCE ignores it */
    /* Several OpenCL devices as one engine (e.g. all GPUs of a machine, or GPU + CPU):
     * device_count indices in cpc_device_get_info order (borrowed, copied; no index twice).
     * The multipliers are split among them in shares of equal expected work and their
     * fixed-point sums added, so the texture is bit-identical to one device's.  With
     * device_count 0 (default) the context runs one device, by device_index. */
    const int32_t* devices;
    size_t device_count;
} cpc_context_options;

/* Fills *options with defaults and sets options->size. */
CPC_API cpc_result cpc_context_options_init(cpc_context_options* options);

/* Creates a context.  options may be NULL (defaults).  On failure *context is
 * set to NULL and the message is readable with cpc_context_last_error(NULL).
 * The caller owns the context and releases it with cpc_context_destroy. */
CPC_API cpc_result cpc_context_create(const cpc_context_options* options, cpc_context* context);

/* Releases the context and sets *context to NULL.  Meshes and fields created
 * with it stay valid (they hold what they need). */
CPC_API cpc_result cpc_context_destroy(cpc_context* context);

/* The message of the last failed call on this context from the calling thread
 * ("" if none).  With context == NULL: the same as cpc_last_error().  The
 * string is owned by the library and valid until the next call on this thread. */
CPC_API const char* cpc_context_last_error(cpc_context context);

/* The message of the last failed call of any kind on the calling thread ("" if
 * none): also covers calls that take no context (cpc_field_*, cpc_mesh_get_info)
 * and a failed cpc_context_create.  Owned by the library; valid until the next
 * call on this thread.  Messages start with the code's name. */
CPC_API const char* cpc_last_error(void);

/* The name of the engine the context runs: "reference" or "opencl"; a static string. */
CPC_API cpc_result cpc_context_get_engine_name(cpc_context context, const char** name);

/* A sentence on what runs the work, e.g. "OpenCL: <device> (<platform>)" or
 * "reference CPU engine, 2 threads (no OpenCL platform or device found)".
 * Owned by the context; valid until it is destroyed. */
CPC_API cpc_result cpc_context_describe(cpc_context context, const char** text);

/* ----------------------------------------------------------------- devices */

typedef struct cpc_device_info {
    size_t size;           /* sizeof(cpc_device_info): set by cpc_device_info_init */
    char name[256];        /* device name */
    char platform[256];    /* platform name */
    char driver[128];      /* driver version */
    int32_t is_gpu;
    int32_t supported;     /* 1 if it has what the kernels need (fp64) */
} cpc_device_info;

/* Number of OpenCL devices over all platforms (0 when there is no platform). */
CPC_API cpc_result cpc_device_get_count(size_t* count);
CPC_API cpc_result cpc_device_info_init(cpc_device_info* info);
/* Describes device `index` (0 <= index < count).  Errors: INVALID_PARAMETER. */
CPC_API cpc_result cpc_device_get_info(size_t index, cpc_device_info* info);

/* ------------------------------------------------------------------ meshes */

typedef enum cpc_scalar_type {
    CPC_SCALAR_FLOAT32 = 0,
    CPC_SCALAR_FLOAT64 = 1
} cpc_scalar_type;

typedef struct cpc_mesh_desc {
    size_t size;               /* sizeof(cpc_mesh_desc): set by cpc_mesh_desc_init */
    const void* positions;     /* vertex_count xyz triples; borrowed, copied */
    int32_t position_type;     /* cpc_scalar_type of the coordinates */
    size_t position_stride;    /* bytes between vertices; 0 = tightly packed */
    size_t vertex_count;
    const uint32_t* triangles; /* triangle_count index triples; borrowed, copied */
    size_t triangle_count;
    const void* uvs;           /* optional per-vertex uv pairs (NULL = none) */
    int32_t uv_type;           /* cpc_scalar_type of the uvs */
    size_t uv_stride;          /* bytes between uv pairs; 0 = tightly packed */
    const void* corner_uvs;    /* optional uvs per triangle corner, tightly packed: corner k of
                                  triangle t at [6t + 2k, 6t + 2k + 2) (seams: a vertex may have
                                  several); borrowed, copied.  Takes precedence over uvs for
                                  atlases */
    int32_t corner_uv_type;    /* cpc_scalar_type of the corner uvs */
} cpc_mesh_desc;

/* Fills *desc with an empty description and sets desc->size. */
CPC_API cpc_result cpc_mesh_desc_init(cpc_mesh_desc* desc);

/* Builds a mesh from caller arrays (copied; the caller keeps ownership).
 * Errors: NULL_ARGUMENT, STRUCT_SIZE, EMPTY_MESH, NONFINITE_VALUE,
 * INDEX_OUT_OF_RANGE, INVALID_PARAMETER (bad stride or type), OUT_OF_MEMORY.
 * Degenerate triangles (repeated index, zero area), boundaries, isolated
 * vertices, several components and non-manifold edges are accepted and
 * counted in cpc_mesh_info.  The caller owns *mesh (cpc_mesh_destroy). */
CPC_API cpc_result cpc_mesh_create(cpc_context context, const cpc_mesh_desc* desc, cpc_mesh* mesh);

/* Loads OBJ, PLY (ascii or binary), OFF or STL through OpenMesh; polygons are
 * fan-triangulated, vertex order is kept, per-vertex UVs are read where the
 * file has them.  Errors: FILE_NOT_FOUND, FILE_READ, FILE_FORMAT and those of
 * cpc_mesh_create.  The caller owns *mesh. */
CPC_API cpc_result cpc_mesh_load(cpc_context context, const char* path, cpc_mesh* mesh);

/* Built-in meshes for demos and tests.  Icosphere of radius `radius` with
 * `subdivisions` loop subdivisions (0..10; 10 * 4^s + 2 vertices). */
CPC_API cpc_result cpc_mesh_create_icosphere(cpc_context context, double radius,
                                             uint32_t subdivisions, cpc_mesh* mesh);
/* Torus around the z axis with major radius R, minor radius r (0 < r < R),
 * segments_u x segments_v quads split into triangles (each >= 3). */
CPC_API cpc_result cpc_mesh_create_torus(cpc_context context, double major_radius,
                                         double minor_radius, uint32_t segments_u,
                                         uint32_t segments_v, cpc_mesh* mesh);
/* A flat width x height rectangle in the z = 0 plane, nx x ny cells (each >= 1).
 * jitter in [0, 0.45] moves interior vertices by up to that fraction of a cell;
 * random_diagonals != 0 picks each cell's diagonal at random.  Both use seed. */
CPC_API cpc_result cpc_mesh_create_grid(cpc_context context, double width, double height,
                                        uint32_t nx, uint32_t ny, double jitter,
                                        int32_t random_diagonals, uint64_t seed,
                                        cpc_mesh* mesh);

typedef struct cpc_image_read_options {
    size_t size;         /* sizeof(cpc_image_read_options): set by cpc_image_read_options_init */
    const char* channel; /* EXR: the channel read (borrowed); default NULL: "Y", else the first */
    int32_t srgb;        /* PNG: 1 = decode sRGB to linear light; default 0 (values / maximum) */
} cpc_image_read_options;

CPC_API cpc_result cpc_image_read_options_init(cpc_image_read_options* options);

/* A grey image as a mesh: one vertex per pixel on a regular grid of width 1
 * (pixel spacing 1 / (width - 1)), vertex j * width + i at (i, j) / (width - 1)
 * with j counting up from the image's bottom row, with the pixel values as the vertex property "value" (cpc_mesh_get_property):
 * an EXR channel, or the first channel of an 8- or 16-bit PNG (grey or colour)
 * in (0, 1], each level k read as (k + 0.5) / 2^bits so none is 0.  Errors:
 * FILE_NOT_FOUND, FILE_READ, FILE_FORMAT (not EXR or PNG, no such channel:
 * the message lists those there are, fewer than 2 x 2 pixels, a non-finite
 * value).  The caller owns *mesh. */
CPC_API cpc_result cpc_mesh_create_from_image(cpc_context context, const char* path,
                                              const cpc_image_read_options* options, cpc_mesh* mesh);

/* Releases the mesh and sets *mesh to NULL.  Fields made from it stay valid. */
CPC_API cpc_result cpc_mesh_destroy(cpc_mesh* mesh);

typedef struct cpc_mesh_info {
    size_t size;                   /* sizeof(cpc_mesh_info): set by cpc_mesh_info_init */
    size_t vertex_count;           /* as given, unused vertices included */
    size_t triangle_count;         /* after triangulation */
    size_t edge_count;             /* distinct undirected edges */
    size_t boundary_edge_count;    /* edges with one triangle */
    size_t nonmanifold_edge_count; /* edges with three or more triangles */
    size_t isolated_vertex_count;  /* vertices in no triangle */
    size_t component_count;        /* connected components of used vertices */
    size_t degenerate_triangle_count; /* repeated index or zero area */
    double area;                   /* total surface area */
    double mean_edge_length;
    double bbox_min[3];
    double bbox_max[3];
    double bbox_diagonal;
    int32_t has_uvs;
} cpc_mesh_info;

/* cpc_mesh_info_init sets info->size; cpc_mesh_get_info fills the info.  Thread safe. */
CPC_API cpc_result cpc_mesh_info_init(cpc_mesh_info* info);
CPC_API cpc_result cpc_mesh_get_info(cpc_mesh mesh, cpc_mesh_info* info);

/* The mesh's vertex positions, xyz per vertex in its order (`capacity` scalars of `type`,
 * at least 3 * vertex count), and its triangles, 3 indices each (capacity >= 3 * triangle
 * count): e.g. for numpy or a 3D application.  Errors: BUFFER_TOO_SMALL, INVALID_PARAMETER
 * (type).  Thread safe. */
CPC_API cpc_result cpc_mesh_get_positions(cpc_mesh mesh, int32_t type, void* dst, size_t capacity);
CPC_API cpc_result cpc_mesh_get_triangles(cpc_mesh mesh, uint32_t* dst, size_t capacity);

/* Distances from vertex `source` to every vertex of the mesh under `metric`
 * (cpc_metric), bounded: vertices at `radius` or farther get +infinity.  dst is
 * caller-owned with `capacity` floats (at least the vertex count).  Errors:
 * INVALID_PARAMETER (source, radius or metric), BUFFER_TOO_SMALL.  Thread safe. */
CPC_API cpc_result cpc_mesh_get_distances(cpc_mesh mesh, uint32_t source, double radius, int32_t metric, float* dst,
                                          size_t capacity);

/* Built-in sources of parameter maps (cpc_params.c_map and the others). */
typedef enum cpc_map_source {
    CPC_MAP_HEIGHT = 0,   /* position along an axis: 0 at the lowest vertex, 1 at the highest */
    CPC_MAP_DISTANCE = 1, /* straight-line distance from a point: 0 at the point, 1 at the farthest vertex */
    CPC_MAP_PROPERTY = 2, /* a per-vertex scalar of the file the mesh was loaded from (e.g. PLY
                             "quality"): 0 at its minimum, 1 at its maximum */
    CPC_MAP_CURVATURE = 3 /* signed mean curvature (cotangent Laplacian, mixed Voronoi areas): 0 at
                             its minimum, 1 at its maximum */
} cpc_map_source;

typedef struct cpc_map_desc {
    size_t size;          /* sizeof(cpc_map_desc): set by cpc_map_desc_init */
    int32_t source;       /* cpc_map_source; default CPC_MAP_HEIGHT */
    int32_t axis;         /* HEIGHT: 0 x, 1 y (default), 2 z */
    double point[3];      /* DISTANCE: the point; default the origin */
    const char* property; /* PROPERTY: its name; borrowed */
    double low, high;     /* the map runs from low (at 0) to high (at 1); default 1, 1 */
} cpc_map_desc;

CPC_API cpc_result cpc_map_desc_init(cpc_map_desc* desc);

/* Fills dst (capacity >= the vertex count) with low + (high - low) t, t the
 * source normalised over the mesh's used vertices as above (0 where the source
 * is constant).  Errors: INVALID_PARAMETER (unknown source or axis, a property
 * the mesh does not have: the message lists those it has), BUFFER_TOO_SMALL. */
CPC_API cpc_result cpc_mesh_make_map(cpc_mesh mesh, const cpc_map_desc* desc, double* dst, size_t capacity);

/* Copies a per-vertex scalar of the file the mesh was loaded from (a PLY
 * vertex property other than positions, normals, uvs and colours), as read,
 * into dst (capacity >= the vertex count): e.g. three of them as the vectors
 * of cpc_params.orientation.  Errors: INVALID_PARAMETER (no such property:
 * the message lists those the mesh has), BUFFER_TOO_SMALL. */
CPC_API cpc_result cpc_mesh_get_property(cpc_mesh mesh, const char* name, double* dst, size_t capacity);

typedef enum cpc_curvature_direction {
    CPC_CURVATURE_MIN = 0, /* the direction in which the surface bends least (a cylinder's axis) */
    CPC_CURVATURE_MAX = 1  /* the direction in which it bends most (around a cylinder) */
} cpc_curvature_direction;

/* Principal curvature directions as a direction field, e.g. for
 * cpc_params.orientation: per vertex a unit tangent (3 values; dst holds
 * capacity >= 3 * vertex count) along the smaller or the larger |principal
 * curvature|, from a least-squares quadric h = a u^2 + b u v + c v^2 over the
 * vertex's one-ring in its tangent plane (its Hessian is the shape operator);
 * zero where the ring cannot fix one (fewer than three neighbours, a
 * degenerate fit), any tangent at umbilics (a sphere).  Errors:
 * INVALID_PARAMETER (which), BUFFER_TOO_SMALL. */
CPC_API cpc_result cpc_mesh_get_curvature_directions(cpc_mesh mesh, int32_t which, double* dst, size_t capacity);

/* ------------------------------------------------------------- parameters */

typedef enum cpc_law {
    CPC_LAW_LOGNORMAL = 0,  /* ln W ~ N(-sigma^2/2, sigma^2) */
    CPC_LAW_LOGPOISSON = 1, /* ln W = lp_lambda (1 - beta) + X ln beta, X ~ Poisson(lp_lambda) */
    CPC_LAW_GAMMA = 2,      /* W ~ Gamma(shape k, scale 1/k) */
    CPC_LAW_UNIFORM = 3,    /* W ~ U(1 - a, 1 + a) */
    CPC_LAW_TWOPOINT = 4    /* W = w1 w.p. p, w2 otherwise; p = (w2 - 1)/(w2 - w1) */
} cpc_law;

typedef enum cpc_pattern {
    CPC_PATTERN_DISK = 0,    /* f = 1 */
    CPC_PATTERN_CONE = 1,    /* f = 1 - rho */
    CPC_PATTERN_SMOOTH = 2,  /* f = (1 - rho^2)^2 */
    CPC_PATTERN_GAUSSIAN = 3 /* f = exp(-4.5 rho^2), truncated at rho = 1 */
} cpc_pattern;

typedef enum cpc_metric {
    CPC_METRIC_GRAPH = 0,    /* Dijkstra along edges (the seed's); balls come out polygonal and
                                about 13% small */
    CPC_METRIC_FMM = 1,      /* straight lines across triangles: a front carrying unfolded
                                sources (accurate geodesics; the default) */
    CPC_METRIC_EUCLIDEAN = 2 /* the front walks the surface, the value is the straight-line
                                distance to the centre (the seed's "cartesian") */
} cpc_metric;

typedef enum cpc_centres {
    CPC_CENTRES_VERTEX = 0, /* multipliers centred at vertices, chosen by effective area (the seed's) */
    CPC_CENTRES_SURFACE = 1 /* uniform points on the surface; fronts start at the triangle's corners */
} cpc_centres;

typedef enum cpc_scale_unit {
    CPC_UNIT_ABSOLUTE = 0,      /* the value is a length in mesh units */
    CPC_UNIT_MEAN_EDGE = 1,     /* the value times the mesh's mean edge length */
    CPC_UNIT_BBOX_DIAGONAL = 2  /* the value times the bounding-box diagonal */
} cpc_scale_unit;

/* Return non-zero to cancel; `fraction` runs from 0 to 1.  Called from the
 * thread that called cpc_field_synthesize, at most a few hundred times. */
typedef int (*cpc_progress_callback)(void* user, double fraction);

typedef struct cpc_params {
    size_t size;          /* sizeof(cpc_params): set by cpc_params_init */
    double l;             /* smallest scale; default 2 mean edge lengths */
    int32_t l_unit;       /* cpc_scale_unit; default CPC_UNIT_MEAN_EDGE */
    double L;             /* largest scale; default 0.25 bounding-box diagonals */
    int32_t L_unit;       /* cpc_scale_unit; default CPC_UNIT_BBOX_DIAGONAL */
    double c;             /* intensity (> 0); default 1 */
    int32_t law;          /* cpc_law; default CPC_LAW_LOGNORMAL */
    double sigma;         /* log-normal; > 0, default 0.4 */
    double lp_lambda;     /* log-Poisson; > 0, default 1 */
    double lp_beta;       /* log-Poisson; in (0,1), default 0.7 */
    double gamma_k;       /* gamma shape; > 0, default 4 */
    double uniform_a;     /* uniform half-width; in (0,1), default 0.5 */
    double tp_w1;         /* two-point low value; in (0,1), default 0.5 */
    double tp_w2;         /* two-point high value; > 1, default 1.5 */
    int32_t pattern;      /* cpc_pattern; default CPC_PATTERN_DISK */
    int32_t metric;       /* cpc_metric; default CPC_METRIC_FMM */
    uint64_t seed;        /* default 1 */
    uint64_t max_multipliers; /* refuse (TOO_MUCH_WORK) above this expected count;
                                 default 2^31 */
    cpc_progress_callback progress; /* optional */
    void* progress_user;  /* passed to progress; borrowed */
    int32_t centres;      /* cpc_centres; default CPC_CENTRES_SURFACE */
    /* Parameters that vary over the surface (the seed's inhomogeneity): per-vertex
     * factors (finite, > 0) of c, of the log-normal sigma, of l and of L, each
     * optional (NULL = uniform), map_length values each; borrowed, copied.  The
     * multiplier density follows the maps (each vertex or triangle draws with
     * its own parameters; a triangle's are the mean of its corners'), and K is
     * the local one, so E[Q] = 1 everywhere.  cpc_mesh_make_map builds maps. */
    const double* c_map;
    const double* sigma_map;
    const double* l_map;
    const double* L_map;
    size_t map_length;    /* values in each map given: the mesh's vertex count */
    /* Oriented patterns: with anisotropy > 1 each pattern becomes an ellipse of
     * the disk's area, axes r sqrt(anisotropy) along a tangent direction field
     * and r / sqrt(anisotropy) across it, measured in the surface.  The field is
     * per-vertex vectors (3 * map_length values, projected on the tangent
     * plane; borrowed, copied) or, when NULL, orientation_axis projected on the
     * surface.  Runs on the CPU threads of the context. */
    double anisotropy;          /* >= 1; default 1 (round patterns) */
    const double* orientation;  /* optional per-vertex direction vectors */
    double orientation_axis[3]; /* default (1, 0, 0) */
    /* Curvature-adapted density (the seed's "local curvature may adapt the
     * multiplier density"): with 1, the density of multipliers of scale r
     * centred where the Gaussian curvature is K is multiplied by pi r^2 over
     * the area of a geodesic ball of radius r on the surface of constant
     * curvature K, (t / sin t)^2 with t = sqrt(K) r / 2 (sinh where K < 0;
     * 1 + K r^2 / 12 + ... either way), so every point is covered at every
     * scale as on the plane and K stays the plane's.  K is per vertex, the
     * angle defect over the mixed Voronoi area (0 on boundaries); a triangle
     * takes its corners' mean.  The factor is kept within [1/4, 4].  Still a
     * Poisson process: candidates drawn at the factor's bound over [l, L] are
     * kept with probability factor / bound, by a uniform of their own.  Runs
     * on the reference engine (or the CPU threads, with orientation). */
    int32_t curvature_density; /* 0 (default) or 1 */
    /* Refuse (TOO_MUCH_WORK) when the expected vertex updates (each used vertex
     * times the multipliers covering it, pi c ln(L / l) on the plane, per
     * texture) exceed this; default 2^30 (geodesic fronts update about 10^6
     * to 10^7 vertices a second on a 2-core CPU). */
    uint64_t max_vertex_updates;
} cpc_params;

/* Fills *params with the defaults above and sets params->size. */
CPC_API cpc_result cpc_params_init(cpc_params* params);

/* What the model predicts on a plane with exact distances, away from the
 * boundary (MODEL.md §5), for the parameters resolved on `mesh` (which sets
 * the units of l and L).  For checking fields against the paper. */
typedef struct cpc_theory {
    size_t size;                  /* sizeof(cpc_theory): set by cpc_theory_init */
    double l, L;                  /* resolved scales */
    double K;                     /* the normalisation */
    double mean_log_q;            /* E[ln Q] */
    double var_log_q;             /* Var[ln Q] */
    double log_correlation_slope; /* d Cov(ln Q(x), ln Q(y)) / d ln |x - y|, l << |x - y| << L (disk) */
    double mean_log_w;            /* E[ln W] */
    double mean_log_w_squared;    /* E[(ln W)^2] */
} cpc_theory;

CPC_API cpc_result cpc_theory_init(cpc_theory* theory);
/* Errors: as cpc_field_synthesize's parameter checks. */
CPC_API cpc_result cpc_params_get_theory(const cpc_params* params, cpc_mesh mesh, cpc_theory* theory);
/* tau(q) = 2 pi c int_0^1 [M(q f) - 1 - q (M(f) - 1)] rho drho: E[Q^q] = (L/l)^tau(q). */
CPC_API cpc_result cpc_params_get_tau(const cpc_params* params, double q, double* tau);

/* ----------------------------------------------------------------- fields */

/* Synthesises a texture on the mesh.  Errors: NULL_ARGUMENT, STRUCT_SIZE,
 * INVALID_PARAMETER (l <= 0, l >= L, c <= 0, NaN, a law parameter out of range;
 * the message names it), TOO_MUCH_WORK, CANCELLED (nothing is leaked and
 * *field is untouched), OUT_OF_MEMORY.  The result is a pure function of the
 * mesh, the parameters and the seed: the same for any thread count.  The
 * caller owns *field (cpc_field_destroy); it keeps what it needs of the mesh. */
CPC_API cpc_result cpc_field_synthesize(cpc_context context, cpc_mesh mesh, const cpc_params* params,
                                        cpc_field* field);

/* Correlated textures for colour: `count` (1..16) fields, each a cascade with
 * the given parameters (the statistics of one texture), made of a process
 * shared by all of intensity correlation * c and one of its own of intensity
 * (1 - correlation) * c, so Corr(ln Q_i, ln Q_j) = correlation (0..1).
 * fields[0..count) are the caller's (cpc_field_destroy each). */
CPC_API cpc_result cpc_field_synthesize_channels(cpc_context context, cpc_mesh mesh, const cpc_params* params,
                                                 double correlation, size_t count, cpc_field* fields);

CPC_API cpc_result cpc_field_destroy(cpc_field* field);

typedef enum cpc_quantity {
    CPC_QUANTITY_LNQ = 0, /* ln Q per vertex */
    CPC_QUANTITY_Q = 1    /* Q = exp(ln Q) per vertex */
} cpc_quantity;

/* Number of values in the field (the mesh's vertex count). */
CPC_API cpc_result cpc_field_get_vertex_count(cpc_field field, size_t* count);

/* Copies one value per vertex, in the mesh's vertex order, into dst (caller
 * owned, `capacity` elements of `type`).  Errors: BUFFER_TOO_SMALL if capacity
 * is below the vertex count.  Isolated vertices get ln Q = -K (no multiplier). */
CPC_API cpc_result cpc_field_get(cpc_field field, int32_t quantity, int32_t type, void* dst,
                                 size_t capacity);

typedef struct cpc_field_stats {
    size_t size;  /* sizeof(cpc_field_stats): set by cpc_field_stats_init */
    double min, max, mean, stddev; /* over vertices used by triangles */
} cpc_field_stats;

CPC_API cpc_result cpc_field_stats_init(cpc_field_stats* stats);
/* Statistics of ln Q or Q over the used vertices. */
CPC_API cpc_result cpc_field_get_stats(cpc_field field, int32_t quantity, cpc_field_stats* stats);
/* The p-th percentile (p in [0, 100]) of ln Q or Q over the used vertices, with
 * linear interpolation between order statistics.  The first few distinct p take
 * time linear in the vertices; after them the values are sorted once and later
 * calls take constant time.  Calls on one field may come from several threads. */
CPC_API cpc_result cpc_field_get_percentile(cpc_field field, int32_t quantity, double p, double* value);

typedef struct cpc_field_report {
    size_t size;               /* sizeof(cpc_field_report): set by cpc_field_report_init */
    double l, L;               /* the scales actually used, in mesh units */
    double c;
    double K;                  /* the normalisation subtracted from ln Q */
    double expected_multipliers; /* mu = c A (l^-2 - L^-2) / 2; local with maps, adapted with
                                    curvature_density */
    uint64_t multipliers;      /* multipliers drawn */
    uint64_t vertex_updates;   /* (multiplier, vertex) contributions accumulated */
    double seconds_setup;      /* parameter resolution and sampling set-up */
    double seconds_synthesis;  /* the fronts and the accumulation */
    double seconds_total;
    const char* engine;        /* static string: the engine that ran, "reference" or "opencl"
                                  (an OpenCL context on a CPU runs non-graph metrics, and any
                                  context runs parameter maps and the curvature-adapted
                                  density, on the reference) */
    int32_t threads;           /* threads the reference engine used; 0 for OpenCL */
    double seconds_upload;     /* mesh to the device (0 when already resident) */
    double seconds_sampling;   /* multiplier counts and draws */
    double seconds_fronts;     /* geodesic fronts and the ln Q reduction */
    double seconds_readback;   /* ln Q back to the host */
} cpc_field_report;

CPC_API cpc_result cpc_field_report_init(cpc_field_report* report);
CPC_API cpc_result cpc_field_get_report(cpc_field field, cpc_field_report* report);

/* Displacement: the field's texture as relief.  Each vertex moves along its
 * unit normal (area-weighted over its triangles) by amount * t, t the
 * quantity normalised over the used vertices, 0 at its minimum and 1 at its
 * maximum (0 everywhere when it is constant). */
typedef struct cpc_displace_options {
    size_t size;      /* sizeof(cpc_displace_options): set by cpc_displace_options_init */
    double amount;    /* mesh units at t = 1 (negative: inwards), |amount| <= 1000 bounding-box
                         diagonals; default 0 */
    int32_t quantity; /* cpc_quantity that sets t: CPC_QUANTITY_LNQ (default) or CPC_QUANTITY_Q */
} cpc_displace_options;

CPC_API cpc_result cpc_displace_options_init(cpc_displace_options* options);

/* A new field with the same values on the displaced mesh (its triangles,
 * uvs and file properties kept): write it as PLY, make an atlas and a preview
 * of its mesh (cpc_field_get_mesh), bake it in CPC_BAKE_VERTEX mode (texel
 * bakes are refused: its multipliers lie on the undisplaced surface).
 * Errors: NULL_ARGUMENT, STRUCT_SIZE, INVALID_PARAMETER (amount not finite or
 * absurd, unknown quantity).  The caller owns *displaced (cpc_field_destroy). */
CPC_API cpc_result cpc_field_displace(cpc_field field, const cpc_displace_options* options, cpc_field* displaced);

/* A new handle to the mesh the field lies on (cpc_mesh_destroy it; the field
 * keeps its own). */
CPC_API cpc_result cpc_field_get_mesh(cpc_field field, cpc_mesh* mesh);

typedef struct cpc_color_options {
    size_t size;            /* sizeof(cpc_color_options): set by cpc_color_options_init */
    double low_percentile;  /* colour range from ln Q's percentiles; default 1 */
    double high_percentile; /* default 99 */
    const char* colormap;   /* as cpc_ply_options.colormap; borrowed */
} cpc_color_options;

CPC_API cpc_result cpc_color_options_init(cpc_color_options* options);

/* The perceptual colour map of ln Q as 8-bit sRGB, 3 bytes each: per vertex of a field (the
 * range over its used vertices, as cpc_field_write_ply colours them), or per texel of an
 * image, row 0 at the top (the range over its covered texels, as its preview).  options may
 * be NULL.  Errors: BUFFER_TOO_SMALL, INVALID_PARAMETER (percentiles, colour map). */
CPC_API cpc_result cpc_field_get_colors(cpc_field field, const cpc_color_options* options, uint8_t* dst,
                                        size_t capacity);

typedef struct cpc_ply_options {
    size_t size;       /* sizeof(cpc_ply_options): set by cpc_ply_options_init */
    int32_t ascii;     /* 0 = binary little endian (default), 1 = ascii */
    int32_t colors;    /* 1 = uchar red green blue from ln Q (default) */
    double low_percentile;  /* colour range from ln Q's percentiles; default 1 */
    double high_percentile; /* default 99 */
    const char* colormap;   /* "flame" (default, NULL), "sea", "earth", "ice", "grey", or a
                               gradient "#rrggbb,#rrggbb[,...]" from low to high; borrowed */
} cpc_ply_options;

CPC_API cpc_result cpc_ply_options_init(cpc_ply_options* options);

/* Writes the field's mesh with per-vertex float q, float lnq and colours to
 * `path`.  The file is written beside the target under a temporary name and
 * renamed over it only when complete: on failure (FILE_WRITE) no partial file
 * is left and an existing file is untouched.  options may be NULL. */
CPC_API cpc_result cpc_field_write_ply(cpc_field field, const char* path,
                                       const cpc_ply_options* options);

typedef struct cpc_gltf_options {
    size_t size;            /* sizeof(cpc_gltf_options): set by cpc_gltf_options_init */
    double low_percentile;  /* colour range as cpc_color_options; default 1 */
    double high_percentile; /* default 99 */
    const char* colormap;   /* borrowed */
} cpc_gltf_options;

CPC_API cpc_result cpc_gltf_options_init(cpc_gltf_options* options);

/* Binary glTF 2.0 (.glb, atomic) of the field's mesh: one primitive with POSITION, NORMAL
 * (area-weighted) and indices.  With an atlas and an image baked on it: TEXCOORD_0 from the
 * atlas (vertices split at uv seams), the colour map of the image embedded as a PNG in the
 * material's pbrMetallicRoughness.baseColorTexture, and Q as a second embedded PNG
 * (16-bit grey, ln Q linear from its minimum to its maximum over the covered texels) named by
 * the material's extras "cpc_q" {"index", "texCoord", "lnq_min", "lnq_max"}: Q = exp(lnq_min
 * + (lnq_max - lnq_min) * value / 65535).  Without them (both NULL): COLOR_0 holds the
 * field's colours per vertex.  Errors: NULL_ARGUMENT (an image without its atlas or the
 * reverse), INVALID_PARAMETER (another mesh's atlas or image, options), FILE_WRITE. */
CPC_API cpc_result cpc_field_write_gltf(cpc_field field, cpc_atlas atlas, cpc_image image, const char* path,
                                        const cpc_gltf_options* options);

/* ---------------------------------------------------------------- atlases */

typedef enum cpc_uv_source {
    CPC_UV_AUTO = 0,    /* the mesh's own uvs when it has them, else generated (default) */
    CPC_UV_MESH = 1,    /* the mesh's own uvs (seams kept); INVALID_PARAMETER if it has none */
    CPC_UV_GENERATE = 2 /* charts grown over nearly flat regions, flattened by least-squares
                           conformal maps and packed, even when the mesh has uvs */
} cpc_uv_source;

typedef struct cpc_atlas_options {
    size_t size;         /* sizeof(cpc_atlas_options): set by cpc_atlas_options_init */
    int32_t uv_source;   /* cpc_uv_source; default CPC_UV_AUTO */
    int32_t resolution;  /* texels along each side of the square image, 16..16384; default 2048 */
    int32_t padding;     /* generated charts: free texels between charts, 0..64; default 4 */
    int32_t gutter;      /* texels each chart is dilated by when baked, 0..256; default 16 */
    cpc_progress_callback progress; /* optional: non-zero cancels (CANCELLED) */
    void* progress_user;            /* passed to progress; borrowed */
    /* Refuse (TOO_MUCH_WORK, before any work) when the atlas and an image baked on it,
     * estimated at 32 bytes a texel (resolution^2 * 32: the texel map, one baked image and
     * its EXR rows; measured 29), exceed this many bytes; default 2^32 (4 GiB). */
    uint64_t max_memory;
} cpc_atlas_options;

CPC_API cpc_result cpc_atlas_options_init(cpc_atlas_options* options);

/* Makes the atlas of the mesh.  Errors: NULL_ARGUMENT, STRUCT_SIZE,
 * INVALID_PARAMETER (an option out of range, CPC_UV_MESH on a mesh without
 * uvs), OUT_OF_MEMORY, CANCELLED (the progress callback asked).  Deterministic.  The caller owns *atlas
 * (cpc_atlas_destroy); it keeps what it needs of the mesh. */
CPC_API cpc_result cpc_atlas_create(cpc_context context, cpc_mesh mesh, const cpc_atlas_options* options,
                                    cpc_atlas* atlas);

/* Releases the atlas and sets *atlas to NULL.  Images made with it stay valid. */
CPC_API cpc_result cpc_atlas_destroy(cpc_atlas* atlas);

typedef struct cpc_atlas_info {
    size_t size;                /* sizeof(cpc_atlas_info): set by cpc_atlas_info_init */
    int32_t resolution;
    int32_t generated;          /* 1 if the uvs were generated, 0 if they are the mesh's */
    size_t triangle_count;
    size_t chart_count;         /* generated charts, or the islands of the mesh's own uvs (triangles
                                   joined across edges whose ends have the same uvs on both sides) */
    double efficiency;          /* share of texels whose centre lies in a triangle */
    size_t covered_texels;      /* texels a triangle touches (conservative coverage) */
    size_t flipped_triangles;   /* uv orientation opposite to their chart's (a mirrored chart's
                                   triangles are not flipped: it counts in mirrored_charts) */
    double area_stretch_mean;   /* max(uv area / surface area, inverse), totals normalised; 1 = none */
    double area_stretch_max;
    double angle_stretch_mean;  /* largest over smallest singular value of the map; 1 = conformal */
    double angle_stretch_max;
    double seconds;             /* to build the atlas */
    size_t mirrored_charts;     /* charts whose uvs are a mirror image of the surface */
    size_t overlapping_texels;  /* texel centres inside triangles of two charts: they show one
                                   chart's texture on the other; not 0 only for a mesh's own uvs, and
                                   then CPC_UV_GENERATE gives an atlas without overlaps */
} cpc_atlas_info;

CPC_API cpc_result cpc_atlas_info_init(cpc_atlas_info* info);
CPC_API cpc_result cpc_atlas_get_info(cpc_atlas atlas, cpc_atlas_info* info);

/* Copies the uvs: corner k of triangle t at dst[6t + 2k] (u) and [6t + 2k + 1]
 * (v), `capacity` scalars of `type` (cpc_scalar_type); v = 0 is the image's
 * bottom row.  Errors: BUFFER_TOO_SMALL below 6 * triangle_count. */
CPC_API cpc_result cpc_atlas_get_uvs(cpc_atlas atlas, int32_t type, void* dst, size_t capacity);

/* Writes the mesh with the atlas's uvs as OBJ (v in the mesh's order, one vt
 * per distinct uv, vertex normals vn area-weighted and split only along the
 * mesh's creases (faces bending more than 60 degrees), smooth shading, f
 * v/vt/vn) and, when texture_name is not NULL, an MTL beside it (the OBJ's
 * path with .mtl) whose map_Kd is texture_name, as given: a colour texture
 * (cpc_image_write_png), not the EXR's data.
 * Both files atomic.  Errors: FILE_WRITE. */
CPC_API cpc_result cpc_atlas_write_obj(cpc_atlas atlas, const char* path, const char* texture_name);

/* The field as PLY (as cpc_field_write_ply) with the atlas's uvs as float
 * s, t: vertices on uv seams are split, one per distinct uv. */
CPC_API cpc_result cpc_atlas_write_ply(cpc_atlas atlas, cpc_field field, const char* path,
                                       const cpc_ply_options* options);

/* ----------------------------------------------------------------- images */

typedef enum cpc_bake_mode {
    CPC_BAKE_VERTEX = 0, /* the field's vertex values interpolated across each triangle (default) */
    CPC_BAKE_TEXEL = 1   /* ln Q evaluated at each texel's own surface point from the fronts, with
                            the field's multipliers: detail below the triangle size, round spots */
} cpc_bake_mode;

typedef struct cpc_bake_options {
    size_t size;                    /* sizeof(cpc_bake_options): set by cpc_bake_options_init */
    int32_t mode;                   /* cpc_bake_mode; default CPC_BAKE_VERTEX */
    cpc_progress_callback progress; /* optional; texel mode */
    void* progress_user;            /* passed to progress; borrowed */
} cpc_bake_options;

CPC_API cpc_result cpc_bake_options_init(cpc_bake_options* options);

/* Bakes the field into the atlas, then dilates each chart by the atlas's
 * gutter; texels beyond hold the mean ln Q.  The field must have been made
 * on the atlas's mesh.  Texel mode runs on the context's CPU threads and is,
 * like the field, the same for any thread count.  Errors: NULL_ARGUMENT,
 * STRUCT_SIZE, INVALID_PARAMETER (another mesh's field, unknown mode),
 * CANCELLED, OUT_OF_MEMORY.  The caller owns *image (cpc_image_destroy). */
CPC_API cpc_result cpc_image_bake(cpc_context context, cpc_field field, cpc_atlas atlas,
                                  const cpc_bake_options* options, cpc_image* image);

CPC_API cpc_result cpc_image_destroy(cpc_image* image);

typedef struct cpc_image_info {
    size_t size;           /* sizeof(cpc_image_info): set by cpc_image_info_init */
    int32_t width, height;
    size_t covered_texels; /* texels a triangle touches */
    size_t gutter_texels;  /* texels filled by dilation */
    double log_q_min, log_q_max, log_q_mean; /* over the covered texels */
    double seconds;        /* to bake */
} cpc_image_info;

CPC_API cpc_result cpc_image_info_init(cpc_image_info* info);
CPC_API cpc_result cpc_image_get_info(cpc_image image, cpc_image_info* info);

/* Copies ln Q or Q per texel, row-major, row 0 at the top (v = 1), into dst
 * (`capacity` values of `type`).  Errors: BUFFER_TOO_SMALL below width * height. */
CPC_API cpc_result cpc_image_get(cpc_image image, int32_t quantity, int32_t type, void* dst, size_t capacity);

/* Per texel: 2 covered by a triangle, 1 gutter, 0 background. */
CPC_API cpc_result cpc_image_get_coverage(cpc_image image, uint8_t* dst, size_t capacity);

typedef enum cpc_exr_channels {
    CPC_EXR_Q = 1,   /* "Y": Q (linear, mean 1) */
    CPC_EXR_LNQ = 2, /* "lnq": ln Q */
    CPC_EXR_RGB = 4  /* "R" "G" "B": the perceptual colour map of ln Q, linear light */
} cpc_exr_channels;

typedef enum cpc_exr_compression {
    /* ZIP where it pays, none where it does not, per file: ZIP for half floats or with RGB
     * (the bunny's 2048 x 2048 half Q: 51% smaller; Q, ln Q and RGB: 43%), else none (its
     * float Q, whose low mantissa bytes are noise: 17% smaller, for 0.1 CPU s more). */
    CPC_EXR_COMPRESSION_AUTO = 0,
    CPC_EXR_COMPRESSION_NONE = 1, /* scanlines stored as they are */
    CPC_EXR_COMPRESSION_ZIP = 2   /* OpenEXR's ZIP: lossless, blocks of 16 scanlines */
} cpc_exr_compression;

typedef struct cpc_exr_options {
    size_t size;            /* sizeof(cpc_exr_options): set by cpc_exr_options_init */
    int32_t channels;       /* cpc_exr_channels bits; default CPC_EXR_Q */
    int32_t half;           /* 1 = 16-bit half floats; default 0 (32-bit float) */
    double low_percentile;  /* RGB range from ln Q's percentiles over covered texels; default 1 */
    double high_percentile; /* default 99 */
    const char* colormap;   /* RGB: as cpc_ply_options.colormap */
    /* cpc_exr_compression; default CPC_EXR_COMPRESSION_AUTO: ZIP for half floats or RGB,
     * else none */
    int32_t compression;
} cpc_exr_options;

CPC_API cpc_result cpc_exr_options_init(cpc_exr_options* options);

/* Scanline EXR, compressed as options->compression says, atomic.
 * Errors: FILE_WRITE, INVALID_PARAMETER. */
CPC_API cpc_result cpc_image_write_exr(cpc_image image, const char* path, const cpc_exr_options* options);

/* A colour texture from three images baked on one atlas (e.g. the fields of
 * cpc_field_synthesize_channels): channels R, G, B holding each one's Q (linear),
 * float or half as options->half says, compressed as options->compression says (AUTO: ZIP
 * for half floats, else none), atomic. */
CPC_API cpc_result cpc_image_write_exr_rgb(cpc_image red, cpc_image green, cpc_image blue, const char* path,
                                           const cpc_exr_options* options);

typedef enum cpc_up_axis {
    CPC_UP_Y = 0,   /* y up (default) */
    CPC_UP_X = 1,
    CPC_UP_Z = 2,
    CPC_UP_AUTO = 3 /* the axis whose lowest side the mesh would rest on: a flat, downward-facing
                       base, or feet spanning a support polygon under its centroid; else the thin
                       axis of a flat mesh (a relief); else y */
} cpc_up_axis;

typedef struct cpc_preview_options {
    size_t size;            /* sizeof(cpc_preview_options): set by cpc_preview_options_init */
    int32_t view_size;      /* pixels of each square view, 16..8192; default 512 */
    int32_t views;          /* views side by side, turned about the up axis, 1..8; default 3 */
    double low_percentile;  /* colour range from ln Q's percentiles over covered texels; default 1 */
    double high_percentile; /* default 99 */
    const char* colormap;   /* as cpc_ply_options.colormap */
    int32_t up;             /* cpc_up_axis: the mesh's axis shown upwards; default CPC_UP_Y */
    /* Refuse (TOO_MUCH_WORK, before rendering) when the render, estimated at 5 bytes a
     * pixel and 4 MiB (view_size^2 * views * 5 + 4 MiB: the image, the PNG's rows, the
     * renderer's threads and the encoder's state), exceeds this many bytes; default 2^32 (4 GiB). */
    uint64_t max_memory;
    /* Called with the fraction rendered (0..1) from the calling thread; non-zero cancels the
     * render (CANCELLED, no file written).  Optional. */
    cpc_progress_callback progress;
    void* progress_user; /* passed to progress; borrowed */
} cpc_preview_options;

CPC_API cpc_result cpc_preview_options_init(cpc_preview_options* options);

/* A PNG of the mesh textured through the atlas (Lambert shading, the
 * perceptual colour map), atomic.  `atlas` must be the image's.  Errors:
 * FILE_WRITE, INVALID_PARAMETER, TOO_MUCH_WORK (options.max_memory), CANCELLED. */
CPC_API cpc_result cpc_image_write_preview(cpc_image image, cpc_atlas atlas, const char* path,
                                           const cpc_preview_options* options);

/* The same render of a colour texture: each image's ln Q, from its low to
 * its high percentile, drives one of red, green and blue. */
CPC_API cpc_result cpc_image_write_preview_rgb(cpc_image red, cpc_image green, cpc_image blue, cpc_atlas atlas,
                                               const char* path, const cpc_preview_options* options);

/* The colour texture for a material's base colour (an OBJ's map_Kd): each
 * texel's ln Q through the perceptual colour map from its low to its high
 * percentile, as the preview and the EXR's RGB show it, one 8-bit sRGB pixel
 * per texel, rows top to bottom, PNG, atomic.  The data (Q, ln Q) stays in
 * the EXR. */
typedef struct cpc_png_options {
    size_t size;            /* sizeof(cpc_png_options): set by cpc_png_options_init */
    double low_percentile;  /* colour range from ln Q's percentiles over covered texels; default 1 */
    double high_percentile; /* default 99 */
    const char* colormap;   /* as cpc_ply_options.colormap; borrowed */
} cpc_png_options;

CPC_API cpc_result cpc_png_options_init(cpc_png_options* options);

/* Errors: NULL_ARGUMENT, STRUCT_SIZE, INVALID_PARAMETER (percentiles, colour
 * map), FILE_WRITE.  options may be NULL. */
CPC_API cpc_result cpc_image_write_png(cpc_image image, const char* path, const cpc_png_options* options);

/* The same of three images baked on one atlas: each one's ln Q, from its low
 * to its high percentile, drives one of red, green and blue (as
 * cpc_image_write_preview_rgb). */
CPC_API cpc_result cpc_image_write_png_rgb(cpc_image red, cpc_image green, cpc_image blue, const char* path,
                                           const cpc_png_options* options);

CPC_API cpc_result cpc_image_get_colors(cpc_image image, const cpc_color_options* options, uint8_t* dst,
                                        size_t capacity);

/* ----------------------------------------------------------------- fitting
 *
 * The inverse problem: the cascade that made a texture.  From ln Q per vertex
 * (or Q, or ln Q + b for any b), cpc_mesh_fit estimates, with the
 * disk pattern: c E[(ln W)^2], l and L from the covariance of ln Q against
 * geodesic distance (MODEL.md §5: s times the lens integral, plus a constant
 * for the field's own mean); the law, log-normal or log-Poisson, from the
 * first three cumulants of ln Q (a compound Poisson sum: the n-th is
 * pi c ln(L/l) E[(ln W)^n]); and, as a check, the exponents tau(q) of the
 * moments of Q coarse-grained over geodesic balls.  Standard errors are a
 * jackknife over spatial blocks 2L wide (one realisation is log-correlated). */

typedef struct cpc_fit_options {
    size_t size;           /* sizeof(cpc_fit_options): set by cpc_fit_options_init */
    int32_t quantity;      /* the values hold CPC_QUANTITY_LNQ (default) or CPC_QUANTITY_Q (> 0) */
    int32_t metric;        /* cpc_metric of the distances; default CPC_METRIC_FMM */
    uint32_t samples;      /* sample centres, 16..100000; default 6000 */
    uint64_t seed;         /* of the centres; default 1 */
    double max_distance;   /* farthest distance measured, in bounding-box diagonals, (0, 1];
                              default 0.3: a pilot fit with an eighth of the centres finds L up to
                              half of it, then the fit measures out to 4 L */
    double law_threshold;  /* log-Poisson when the third cumulant of ln Q lies more than this many
                              standard errors from the log-normal's of the same J and variance, above
                              or below (|law_z| > law_threshold); default 2 */
    int32_t threads;       /* worker threads; 0 = all hardware threads */
} cpc_fit_options;

CPC_API cpc_result cpc_fit_options_init(cpc_fit_options* options);

typedef struct cpc_fit_value {
    double value;
    double se;  /* jackknife standard error; NaN with fewer than two blocks */
} cpc_fit_value;

#define CPC_FIT_MOMENTS 3 /* orders of tau(q): 0.5, 2, 3 */
#define CPC_FIT_BINS 40   /* most covariance points reported */

typedef struct cpc_fit_report {
    size_t size;                        /* sizeof(cpc_fit_report): set by cpc_fit_report_init */
    int32_t law;                        /* CPC_LAW_LOGNORMAL or CPC_LAW_LOGPOISSON */
    double law_z;                       /* (third cumulant - the log-normal's) / its standard error */
    char reason[320];                   /* why that law, one sentence */
    cpc_fit_value c_mean_log_w_squared; /* c E[(ln W)^2]: minus the log-covariance slope over pi */
    cpc_fit_value l, L;                 /* in mesh units */
    cpc_fit_value c;
    cpc_fit_value sigma;                /* log-normal (0 otherwise); where the data cannot tell it
                                           from 0, the one that makes c = 8 */
    cpc_fit_value lp_lambda, lp_beta;   /* log-Poisson (0 otherwise) */
    cpc_fit_value mean_q;               /* E[Q] of the values as given (before b) */
    cpc_fit_value mean_log_q;           /* E[ln Q], normalised so that E[Q] = 1 */
    cpc_fit_value var_log_q;            /* Var[ln Q] */
    cpc_fit_value third_cumulant;       /* of ln Q */
    double third_cumulant_lognormal;    /* what the log-normal of the same J and variance has */
    double log_offset;                  /* b making E[Q] = 1: ln Q = ln of the values + b */
    double tau_q[CPC_FIT_MOMENTS];      /* orders */
    cpc_fit_value tau[CPC_FIT_MOMENTS]; /* coarse-grained over balls of radii l..L */
    double tau_model[CPC_FIT_MOMENTS];  /* of the fitted model */
    double tau_chi2;                    /* sum of ((tau - model) / se)^2 over tau_dof orders */
    int32_t tau_dof;
    int32_t bins;                       /* covariance points: distance 0 (the variance) first */
    double bin_distance[CPC_FIT_BINS];
    cpc_fit_value bin_covariance[CPC_FIT_BINS];
    double bin_model[CPC_FIT_BINS];     /* the fitted curve there */
    double covariance_chi2;             /* sum of ((covariance - model) / se)^2 */
    int32_t covariance_dof;             /* points - 4 */
    size_t vertices, centres, blocks;
    double block_size;                  /* side of the blocks, mesh units */
} cpc_fit_report;

CPC_API cpc_result cpc_fit_report_init(cpc_fit_report* report);

/* Fits the cascade to `values` (count = the mesh's vertex count; borrowed;
 * finite, and > 0 for CPC_QUANTITY_Q) on `mesh`.  Deterministic for a seed,
 * whatever the thread count.  Errors: NULL_ARGUMENT, STRUCT_SIZE,
 * INVALID_PARAMETER (an option out of range, count not the vertex count, a
 * non-finite or non-positive value, a constant texture, fewer than 64 used
 * vertices, a covariance that fits no cascade: the message says which). */
CPC_API cpc_result cpc_mesh_fit(cpc_mesh mesh, const double* values, size_t count, const cpc_fit_options* options,
                                cpc_fit_report* report);

/* The fitted model as parameters over the defaults: law and its parameters,
 * c, l and L absolute (the fitted mesh's units), disk pattern, fmm metric. */
CPC_API cpc_result cpc_fit_report_get_params(const cpc_fit_report* report, cpc_params* params);

/* ============================================================ experimental
 *
 * Shares, blocks and packing: one texture made by several processes.  These
 * calls work and are tested, but their names, arguments and the packed bytes
 * may still change in a minor version; the rest of this header is what 1.0
 * freezes. */

/* ------------------------------------------------- one texture in pieces
 *
 * A texture is the sum over its multipliers of ln W f(d/r), kept per vertex as
 * 64-bit integers in units of 2^-32 (CPC_FIXED_POINT_SCALE), so pieces of the
 * work add up exactly, in any order: on several processes or machines (e.g.
 * with MPI_Reduce on MPI_INT64_T), each runs a share and the integer sums are
 * added.  Passing the total to cpc_field_create_from_sums gives, bit for bit,
 * the field cpc_field_synthesize gives.  Channels (cpc_field_synthesize_channels) are not
 * split; each is one cpc_params. */

#define CPC_FIXED_POINT_SCALE 4294967296.0

/* Adds, into sums (caller-owned, capacity >= the vertex count, in the mesh's
 * vertex order; not cleared first), the contributions of the multipliers of
 * share `share_index` of `share_count`: contiguous runs of centres of equal
 * expected work, the same split on every process.  The shares 0..share_count-1
 * together hold every multiplier once.  On a block (cpc_mesh_create_block) only
 * the multipliers centred in what the block owns are drawn, keyed by the whole
 * mesh's numbering.  Errors: those of cpc_field_synthesize, INVALID_PARAMETER
 * (share_index >= share_count, or a block's halo narrower than the largest
 * reach: the message gives both), BUFFER_TOO_SMALL.  report (optional, NULL
 * = none; its size set by cpc_field_report_init) receives the share's counts,
 * engine and timings; its K and statistics are the whole texture's. */
CPC_API cpc_result cpc_field_synthesize_share(cpc_context context, cpc_mesh mesh, const cpc_params* params,
                                              uint32_t share_index, uint32_t share_count, int64_t* sums,
                                              size_t capacity, cpc_field_report* report);

/* The field of the total sums of every share (count values, the mesh's vertex
 * count) with the parameters they were made with: K subtracted as
 * cpc_field_synthesize does.  The report's counts and timings are 0 (the pieces
 * know them).  The caller owns *field.  Errors: INVALID_PARAMETER (count, or
 * the parameters' own errors). */
CPC_API cpc_result cpc_field_create_from_sums(cpc_mesh mesh, const cpc_params* params, const int64_t* sums,
                                              size_t count, cpc_field* field);

/* ---------------------------------------------------------- mesh blocks
 *
 * For meshes shared out between processes: block `index` of `count` is a mesh
 * of its own holding the vertices it owns (a recursive bisection of the whole
 * mesh balanced by area, the same on every process) and every vertex within
 * `halo` of them, with the corners of the triangles they touch.  Synthesised
 * with cpc_field_synthesize_share, a block draws the multipliers centred in what it
 * owns, with the whole mesh's keys and scales, and its sums on every vertex it
 * holds are the contributions of those multipliers: adding each block's sums
 * into the vertices' owners (cpc_mesh_get_block_vertices) gives the whole
 * mesh's sums.  The halo must reach as far as the largest pattern
 * (cpc_params_get_reach); a narrower one is refused when synthesising. */

typedef struct cpc_block_desc {
    size_t size;    /* sizeof(cpc_block_desc): set by cpc_block_desc_init */
    uint32_t index; /* 0 <= index < count; default 0 */
    uint32_t count; /* blocks the mesh is cut into; default 1 */
    double halo;    /* width kept around the owned region, in mesh units; default 0 */
} cpc_block_desc;

CPC_API cpc_result cpc_block_desc_init(cpc_block_desc* desc);

/* Block desc->index of the mesh; the caller owns *block (cpc_mesh_destroy).
 * Errors: INVALID_PARAMETER (index >= count, count 0, halo NaN or negative, a
 * mesh that is a block already). */
CPC_API cpc_result cpc_mesh_create_block(cpc_mesh mesh, const cpc_block_desc* desc, cpc_mesh* block);

typedef struct cpc_block_info {
    size_t size;                  /* sizeof(cpc_block_info): set by cpc_block_info_init */
    int32_t is_block;             /* 0 for a whole mesh (then the rest describes it as block 0 of 1) */
    uint32_t index, count;
    double halo;
    size_t whole_vertex_count;    /* of the mesh the block was cut from */
    size_t whole_triangle_count;
    size_t owned_vertex_count;    /* vertices this block owns */
    size_t halo_vertex_count;     /* vertices it holds for others */
} cpc_block_info;

CPC_API cpc_result cpc_block_info_init(cpc_block_info* info);
CPC_API cpc_result cpc_mesh_get_block_info(cpc_mesh mesh, cpc_block_info* info);

/* For each vertex of a block: its index in the whole mesh (whole_index) and the
 * block that owns it (owner); either may be NULL; capacity >= the vertex count.
 * On a whole mesh: the identity and 0.  Errors: BUFFER_TOO_SMALL. */
CPC_API cpc_result cpc_mesh_get_block_vertices(cpc_mesh mesh, uint32_t* whole_index, uint32_t* owner,
                                               size_t capacity);

/* The farthest a pattern of these parameters reaches from its centre on this
 * mesh (L, times the largest L_map factor, times sqrt(anisotropy) for oriented
 * patterns), in mesh units: the least halo a block needs. */
CPC_API cpc_result cpc_params_get_reach(const cpc_params* params, cpc_mesh mesh, double* reach);

/* A mesh as bytes, to send to another process (e.g. a block to the rank that
 * synthesises it, which then never holds the whole mesh) or to keep: its
 * positions, triangles, uvs, per-vertex properties and, for a block, where it
 * comes from.  Writes *size; with dst NULL only *size (the bytes needed),
 * else dst (caller-owned, capacity bytes) receives them.  Errors:
 * BUFFER_TOO_SMALL.  Thread safe. */
CPC_API cpc_result cpc_mesh_pack(cpc_mesh mesh, void* dst, size_t capacity, size_t* size);

/* The mesh of bytes from cpc_mesh_pack (of this library version), the same
 * as the one packed: the same textures, blocks included.  src is borrowed.
 * Errors: FILE_FORMAT (not such bytes, or parts that disagree: the message
 * says which), and those of cpc_mesh_create. */
CPC_API cpc_result cpc_mesh_unpack(cpc_context context, const void* src, size_t size, cpc_mesh* mesh);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* CPC_H */
