/* Scene files (see scene.h and docs/scenes.md). */
#include "scene.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "simmath.h"

/* Largest coordinate accepted in a scene (m). */
#define SCENE_MAX_M 10.0
/* Largest component of a direction vector (directions are normalised). */
#define SCENE_MAX_DIR 1e3

static const double nominal_seed_deg[6] = {0.0, -90.0, 90.0, -90.0, -90.0, 0.0};

static void set_msg(char *msg, size_t size, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static void set_msg(char *msg, size_t size, const char *fmt, ...)
{
    va_list ap;
    if (msg == NULL || size == 0u) {
        return;
    }
    va_start(ap, fmt);
    (void)vsnprintf(msg, size, fmt, ap);
    va_end(ap);
}

/* A failure of a value the getters accepted but the scene cannot use. */
static sc_status key_error(sc_kv *kv, const char *key, const char *what)
{
    (void)snprintf(kv->message, sizeof kv->message, "%s:%u: %s %s", kv->name, sc_kv_line(kv, key), key, what);
    return SC_ERR_BAD_CONFIG;
}

static void make_key(char *out, size_t size, const char *section, const char *key)
{
    (void)snprintf(out, size, "%s.%s", section, key);
}

typedef struct {
    double stiffness, damping, friction, friction_damping;
} contact_params;

#define TRY(expr) SC_KV_TRY(st, expr)

/* A required direction (normalised). */
static sc_status get_dir(sc_kv *kv, const char *section, const char *name, double out[3])
{
    char key[SC_KV_MAX_KEY + 16];
    sc_status st;
    make_key(key, sizeof key, section, name);
    TRY(sc_kv_vec(kv, key, out, 3u, -SCENE_MAX_DIR, SCENE_MAX_DIR));
    if (!(sv_normalize(out) > 1e-9)) {
        return key_error(kv, key, "must not be the zero vector");
    }
    return SC_OK;
}

static sc_status get_point(sc_kv *kv, const char *section, const char *name, double out[3])
{
    char key[SC_KV_MAX_KEY + 16];
    make_key(key, sizeof key, section, name);
    return sc_kv_vec(kv, key, out, 3u, -SCENE_MAX_M, SCENE_MAX_M);
}

static sc_status get_real(sc_kv *kv, const char *section, const char *name, double *out, double lo, double hi)
{
    char key[SC_KV_MAX_KEY + 16];
    make_key(key, sizeof key, section, name);
    return sc_kv_real(kv, key, out, lo, hi);
}

/* Append a face named base[.suffix]; returns it or NULL (message set) when full or named twice. */
static sim_surface *new_face(sim_scene *sc, sc_kv *kv, const char *section, const char *base, const char *suffix,
                             const char *type, const contact_params *cp)
{
    sim_surface *s;
    char name[2u * SIM_NAME_MAX];
    unsigned i;
    (void)snprintf(name, sizeof name, "%s%s%s", base, suffix != NULL ? "." : "", suffix != NULL ? suffix : "");
    if (strlen(name) >= SIM_NAME_MAX) {
        (void)snprintf(kv->message, sizeof kv->message, "%s: [%s]: surface name '%s' longer than %u characters",
                       kv->name, section, name, SIM_NAME_MAX - 1u);
        return NULL;
    }
    for (i = 0; i < sc->surface_count; ++i) {
        if (strcmp(sc->surface[i].name, name) == 0) {
            (void)snprintf(kv->message, sizeof kv->message, "%s: [%s]: surface name '%s' used twice", kv->name,
                           section, name);
            return NULL;
        }
    }
    if (sc->surface_count >= SIM_MAX_SURFACES) {
        (void)snprintf(kv->message, sizeof kv->message, "%s: [%s]: more than %u surfaces", kv->name, section,
                       SIM_MAX_SURFACES);
        return NULL;
    }
    s = &sc->surface[sc->surface_count++];
    memset(s, 0, sizeof *s);
    memcpy(s->name, name, strlen(name) + 1u); /* length checked above */
    (void)snprintf(s->type, sizeof s->type, "%s", type);
    s->stiffness_n_m = cp->stiffness;
    s->damping_n_s_m = cp->damping;
    s->friction = cp->friction;
    s->friction_damping_n_s_m = cp->friction_damping;
    return s;
}

static sc_status parse_surface(sim_scene *sc, sc_kv *kv, const char *section, const contact_params *defaults)
{
    static const char *const types[] = {"plane", "cylinder", "cone", "vgroove", "ring_groove"};
    const char *base = section + strlen("surface.");
    char key[SC_KV_MAX_KEY + 16];
    contact_params cp = *defaults;
    unsigned type = 0;
    sc_status st;
    if (*base == '\0') {
        (void)snprintf(kv->message, sizeof kv->message, "%s: [%s]: a surface needs a name: [surface.NAME]", kv->name,
                       section);
        return SC_ERR_BAD_CONFIG;
    }
    make_key(key, sizeof key, section, "type");
    TRY(sc_kv_choice(kv, key, types, 5u, &type));
    make_key(key, sizeof key, section, "stiffness_n_m");
    TRY(sc_kv_real_opt(kv, key, &cp.stiffness, defaults->stiffness, SIM_STIFFNESS_MIN, SIM_STIFFNESS_MAX));
    make_key(key, sizeof key, section, "damping_n_s_m");
    TRY(sc_kv_real_opt(kv, key, &cp.damping, defaults->damping, 0.0, 1e7));
    make_key(key, sizeof key, section, "friction");
    TRY(sc_kv_real_opt(kv, key, &cp.friction, defaults->friction, 0.0, 10.0));
    make_key(key, sizeof key, section, "friction_damping_n_s_m");
    TRY(sc_kv_real_opt(kv, key, &cp.friction_damping, defaults->friction_damping, 1.0, 1e9));

    if (type == 0u) { /* plane */
        double p[3], n[3], u[3], ur[2], vr[2];
        sim_surface *s;
        int bounded;
        TRY(get_point(kv, section, "point_m", p));
        TRY(get_dir(kv, section, "normal", n));
        make_key(key, sizeof key, section, "u_axis");
        bounded = sc_kv_has(kv, key);
        if (bounded) {
            TRY(get_dir(kv, section, "u_axis", u));
            if (fabs(sc_v3_dot(u, n)) > 1e-3) {
                return key_error(kv, key, "must be perpendicular to the normal");
            }
        }
        s = new_face(sc, kv, section, base, NULL, types[type], &cp);
        if (s == NULL) {
            return SC_ERR_BAD_CONFIG;
        }
        (void)sim_surface_plane(s, p, n, bounded ? u : NULL);
        if (bounded) {
            make_key(key, sizeof key, section, "u_range_m");
            TRY(sc_kv_vec(kv, key, ur, 2u, -SCENE_MAX_M, SCENE_MAX_M));
            if (!(ur[0] < ur[1])) {
                return key_error(kv, key, "must be increasing (min max)");
            }
            make_key(key, sizeof key, section, "v_range_m");
            TRY(sc_kv_vec(kv, key, vr, 2u, -SCENE_MAX_M, SCENE_MAX_M));
            if (!(vr[0] < vr[1])) {
                return key_error(kv, key, "must be increasing (min max)");
            }
            s->u_range[0] = ur[0];
            s->u_range[1] = ur[1];
            s->v_range[0] = vr[0];
            s->v_range[1] = vr[1];
        }
        return SC_OK;
    }
    if (type == 1u) { /* cylinder */
        static const char *const facings[] = {"out", "in"};
        double o[3], a[3], radius, tr[2];
        unsigned facing = 0;
        sim_surface *s;
        TRY(get_point(kv, section, "axis_point_m", o));
        TRY(get_dir(kv, section, "axis", a));
        TRY(get_real(kv, section, "radius_m", &radius, 1e-4, SCENE_MAX_M));
        make_key(key, sizeof key, section, "axial_range_m");
        TRY(sc_kv_vec(kv, key, tr, 2u, -SCENE_MAX_M, SCENE_MAX_M));
        if (!(tr[0] < tr[1])) {
            return key_error(kv, key, "must be increasing (min max)");
        }
        make_key(key, sizeof key, section, "facing");
        TRY(sc_kv_choice_opt(kv, key, facings, 2u, &facing, 0u));
        s = new_face(sc, kv, section, base, NULL, types[type], &cp);
        if (s == NULL) {
            return SC_ERR_BAD_CONFIG;
        }
        (void)sim_surface_revolved(s, o, a, tr[0], radius, tr[1], radius, facing == 0u ? 'o' : 'i');
        return SC_OK;
    }
    if (type == 2u) { /* cone */
        static const char *const facings[] = {"out", "in", "up", "down"};
        static const char fc[] = {'o', 'i', 'u', 'd'};
        double o[3], a[3], prof[4];
        unsigned facing = 0;
        sim_surface *s;
        TRY(get_point(kv, section, "axis_point_m", o));
        TRY(get_dir(kv, section, "axis", a));
        make_key(key, sizeof key, section, "profile_m");
        TRY(sc_kv_vec(kv, key, prof, 4u, -SCENE_MAX_M, SCENE_MAX_M));
        if (prof[1] < 0.0 || prof[3] < 0.0) {
            return key_error(kv, key, "radii (2nd and 4th numbers) must be >= 0");
        }
        make_key(key, sizeof key, section, "facing");
        TRY(sc_kv_choice(kv, key, facings, 4u, &facing));
        s = new_face(sc, kv, section, base, NULL, types[type], &cp);
        if (s == NULL) {
            return SC_ERR_BAD_CONFIG;
        }
        if (sim_surface_revolved(s, o, a, prof[0], prof[1], prof[2], prof[3], fc[facing]) != 0) {
            make_key(key, sizeof key, section, "profile_m");
            return key_error(kv, key, "is a degenerate segment or cannot face the way 'facing' says");
        }
        return SC_OK;
    }
    if (type == 3u) { /* vgroove: two half-spaces meeting at the seam line */
        double p[3], axis[3], open[3], side[3], angle, width = HUGE_VAL, half, nl[3], nr[3], dl[3], dr[3];
        sim_surface *left, *right;
        TRY(get_point(kv, section, "seam_point_m", p));
        TRY(get_dir(kv, section, "seam_axis", axis));
        TRY(get_dir(kv, section, "opening", open));
        if (fabs(sc_v3_dot(axis, open)) > 1e-3) {
            make_key(key, sizeof key, section, "opening");
            return key_error(kv, key, "must be perpendicular to seam_axis");
        }
        sc_v3_axpy(open, -sc_v3_dot(open, axis), axis, open);
        (void)sv_normalize(open);
        TRY(get_real(kv, section, "angle_deg", &angle, 10.0, 170.0));
        make_key(key, sizeof key, section, "width_m");
        TRY(sc_kv_real_opt(kv, key, &width, HUGE_VAL, 1e-4, SCENE_MAX_M));
        half = 0.5 * angle * SC_PI / 180.0;
        sc_v3_cross(open, axis, side); /* "left" when looking along the seam with the opening up */
        {
            const double c = cos(half), s = sin(half);
            int k;
            for (k = 0; k < 3; ++k) {
                dl[k] = c * open[k] + s * side[k]; /* up the left flank */
                dr[k] = c * open[k] - s * side[k];
                nl[k] = s * open[k] - c * side[k];
                nr[k] = s * open[k] + c * side[k];
            }
        }
        left = new_face(sc, kv, section, base, "left", types[type], &cp);
        if (left == NULL) {
            return SC_ERR_BAD_CONFIG;
        }
        right = new_face(sc, kv, section, base, "right", types[type], &cp);
        if (right == NULL) {
            return SC_ERR_BAD_CONFIG;
        }
        (void)sim_surface_plane(left, p, nl, axis);
        (void)sim_surface_plane(right, p, nr, axis);
        if (width < HUGE_VAL) {
            /* bounded at `width` up the flank, unbounded past the seam (inside the other flank's solid) */
            if (sc_v3_dot(left->v, dl) > 0.0) {
                left->v_range[1] = width;
            } else {
                left->v_range[0] = -width;
            }
            if (sc_v3_dot(right->v, dr) > 0.0) {
                right->v_range[1] = width;
            } else {
                right->v_range[0] = -width;
            }
        }
        return SC_OK;
    }
    { /* ring_groove: a V-groove around an axis (a pulley's groove): two cone flanks */
        double o[3], a[3], r0, angle, width, half, c, s, ext;
        sim_surface *upper, *lower;
        TRY(get_point(kv, section, "axis_point_m", o));
        TRY(get_dir(kv, section, "axis", a));
        TRY(get_real(kv, section, "radius_m", &r0, 1e-3, SCENE_MAX_M));
        TRY(get_real(kv, section, "angle_deg", &angle, 10.0, 170.0));
        TRY(get_real(kv, section, "width_m", &width, 1e-4, SCENE_MAX_M));
        half = 0.5 * angle * SC_PI / 180.0;
        c = cos(half);
        s = sin(half);
        /* extend each flank past the groove bottom (inside the other flank's solid), staying off the axis */
        ext = width;
        if (ext * c > 0.5 * r0) {
            ext = 0.5 * r0 / c;
        }
        upper = new_face(sc, kv, section, base, "plus", types[type], &cp);
        if (upper == NULL) {
            return SC_ERR_BAD_CONFIG;
        }
        lower = new_face(sc, kv, section, base, "minus", types[type], &cp);
        if (lower == NULL) {
            return SC_ERR_BAD_CONFIG;
        }
        /* flank on the +axis side ("plus"): from the bottom (0, r0) out along (s, c); normal (-c, s) */
        (void)sim_surface_revolved(upper, o, a, -ext * s, r0 - ext * c, width * s, r0 + width * c, 'o');
        /* flank on the -axis side ("minus"): along (-s, c); normal (c, s) */
        (void)sim_surface_revolved(lower, o, a, ext * s, r0 - ext * c, -width * s, r0 + width * c, 'o');
        return SC_OK;
    }
}

void sim_scene_set_stiffness(sim_scene *scene, double stiffness_n_m)
{
    unsigned k;
    for (k = 0; k < scene->surface_count; ++k) {
        scene->surface[k].stiffness_n_m = stiffness_n_m;
    }
}

int sim_scene_find_surface(const sim_scene *scene, const char *name)
{
    unsigned i;
    for (i = 0; i < scene->surface_count; ++i) {
        if (strcmp(scene->surface[i].name, name) == 0) {
            return (int)i;
        }
    }
    return -1;
}

static sc_status parse_scene(sim_scene *sc, sc_kv *kv, sc_kv *tool_kv)
{
    static const char *const frames[] = {"tool", "flange"};
    static const double gravity_def[3] = {0.0, 0.0, -9.81};
    static const double zero3[3] = {0.0, 0.0, 0.0};
    double pos[3], rpy[3], seed_deg[6], v;
    contact_params cp;
    unsigned i, frame = 0;
    long n = 0;
    sc_status st;
    const char *section;

    TRY(sc_kv_word(kv, "scene.name", sc->name, sizeof sc->name));
    TRY(sc_kv_path(kv, "scene.tool", sc->tool_path, sizeof sc->tool_path));
    TRY(sc_kv_real_opt(kv, "scene.step_s", &sc->step_s, 0.001, 1e-5, 0.1));
    TRY(sc_kv_int_opt(kv, "scene.substeps", &n, 1, 1, 100));
    sc->substeps = (unsigned)n;
    TRY(sc_kv_vec_opt(kv, "scene.gravity_m_s2", sc->gravity, 3u, gravity_def, -100.0, 100.0));

    TRY(sc_kv_choice_opt(kv, "start.frame", frames, 2u, &frame, 0u));
    sc->start_frame = frame == 0u ? SIM_START_TOOL : SIM_START_FLANGE;
    TRY(sc_kv_vec(kv, "start.position_m", pos, 3u, -SCENE_MAX_M, SCENE_MAX_M));
    if (sc_kv_has(kv, "start.z_axis") || sc_kv_has(kv, "start.x_axis")) {
        /* orientation by axes: z = the tool axis, x projected perpendicular to it */
        double z[3], x[3], y[3];
        int k;
        if (sc_kv_has(kv, "start.rpy_deg")) {
            return key_error(kv, "start.rpy_deg", "cannot be combined with start.z_axis / start.x_axis");
        }
        TRY(get_dir(kv, "start", "z_axis", z));
        TRY(get_dir(kv, "start", "x_axis", x));
        sc_v3_axpy(x, -sc_v3_dot(x, z), z, x);
        if (!(sv_normalize(x) > 1e-3)) {
            return key_error(kv, "start.x_axis", "must not be parallel to start.z_axis");
        }
        sc_v3_cross(z, x, y);
        for (k = 0; k < 3; ++k) {
            sc->start_pose.rot[k][0] = x[k];
            sc->start_pose.rot[k][1] = y[k];
            sc->start_pose.rot[k][2] = z[k];
        }
        sc_v3_copy(pos, sc->start_pose.origin);
    } else {
        TRY(sc_kv_vec(kv, "start.rpy_deg", rpy, 3u, -360.0, 360.0));
        sc_frame_from_pos_rpy_deg(pos, rpy, &sc->start_pose);
    }
    TRY(sc_kv_vec_opt(kv, "start.seed_deg", seed_deg, 6u, nominal_seed_deg, -360.0, 360.0));
    for (i = 0; i < 6u; ++i) {
        sc->seed_rad[i] = seed_deg[i] * SC_PI / 180.0;
    }
    TRY(sc_kv_int_opt(kv, "start.ik_iterations", &n, 200, 1, 10000));
    sc->ik_iterations = (unsigned)n;

    TRY(sc_kv_real_opt(kv, "contact.stiffness_n_m", &cp.stiffness, SIM_DEFAULT_STIFFNESS, SIM_STIFFNESS_MIN,
                       SIM_STIFFNESS_MAX));
    TRY(sc_kv_real_opt(kv, "contact.damping_n_s_m", &cp.damping, SIM_DEFAULT_DAMPING, 0.0, 1e7));
    TRY(sc_kv_real_opt(kv, "contact.friction", &cp.friction, SIM_DEFAULT_FRICTION, 0.0, 10.0));
    TRY(sc_kv_real_opt(kv, "contact.friction_damping_n_s_m", &cp.friction_damping, SIM_DEFAULT_FRICTION_DAMPING, 1.0,
                       1e9));

    TRY(sc_kv_real_opt(kv, "sensor.noise_force_n", &sc->sensor.noise_force_n, 0.0, 0.0, 100.0));
    TRY(sc_kv_real_opt(kv, "sensor.noise_torque_nm", &sc->sensor.noise_torque_nm, 0.0, 0.0, 10.0));
    TRY(sc_kv_vec_opt(kv, "sensor.bias_force_n", sc->sensor.bias, 3u, zero3, -1000.0, 1000.0));
    TRY(sc_kv_vec_opt(kv, "sensor.bias_torque_nm", sc->sensor.bias + 3, 3u, zero3, -100.0, 100.0));
    TRY(sc_kv_vec_opt(kv, "sensor.bias_ramp_force_n_per_s", sc->sensor.bias_ramp, 3u, zero3, -10.0, 10.0));
    TRY(sc_kv_vec_opt(kv, "sensor.bias_ramp_torque_nm_per_s", sc->sensor.bias_ramp + 3, 3u, zero3, -1.0, 1.0));
    TRY(sc_kv_real_opt(kv, "sensor.filter_hz", &sc->sensor.filter_hz, 0.0, 0.0, 1e5));
    TRY(sc_kv_int_opt(kv, "sensor.seed", &n, 1, 0, 2147483647L));
    sc->sensor.seed = (uint64_t)n;
    TRY(sc_kv_real_opt(kv, "sensor.range_force_n", &sc->sensor.range_force_n, 1000.0, 1.0, 8000.0));
    TRY(sc_kv_real_opt(kv, "sensor.range_torque_nm", &sc->sensor.range_torque_nm, 100.0, 0.1, 800.0));

    for (i = 0; (section = sc_kv_section_at(kv, "surface", i)) != NULL; ++i) {
        if (strncmp(section, "surface.", 8u) != 0) {
            (void)snprintf(kv->message, sizeof kv->message, "%s: [%s]: surface sections are named [surface.NAME]",
                           kv->name, section);
            return SC_ERR_BAD_CONFIG;
        }
        TRY(parse_surface(sc, kv, section, &cp));
    }
    if (sc->surface_count == 0u) {
        (void)snprintf(kv->message, sizeof kv->message, "%s: no [surface.NAME] section", kv->name);
        return SC_ERR_BAD_CONFIG;
    }

    st = sim_tool_load(&sc->tool, sc->tool_path, tool_kv);
    if (st != SC_OK) {
        (void)snprintf(kv->message, sizeof kv->message, "%s", sc_kv_message(tool_kv));
        return st;
    }

    sc->expect_count = 0;
    for (i = 0; i < sc->tool.vertex_count; ++i) {
        char key[32], name[SIM_NAME_MAX + 8];
        int idx;
        (void)snprintf(key, sizeof key, "expect.v%u", i);
        if (!sc_kv_has(kv, key)) {
            continue;
        }
        TRY(sc_kv_word(kv, key, name, sizeof name));
        idx = sim_scene_find_surface(sc, name);
        if (idx < 0) {
            return key_error(kv, key, "names no surface of this scene");
        }
        sc->expect[sc->expect_count].vertex = i;
        sc->expect[sc->expect_count].surface = (unsigned)idx;
        sc->expect_count++;
    }
    TRY(sc_kv_vec_opt(kv, "expect.approach", sc->approach, 3u, zero3, -SCENE_MAX_DIR, SCENE_MAX_DIR));
    v = sv_normalize(sc->approach);
    if (sc_kv_has(kv, "expect.approach") && !(v > 1e-9)) {
        return key_error(kv, "expect.approach", "must not be the zero vector");
    }
    return SC_OK;
}

sc_status sim_scene_from_kv(sim_scene *scene, sc_kv *kv, sc_kv *tool_kv, char *msg, size_t msg_size)
{
    sc_status st;
    if (scene == NULL || kv == NULL || tool_kv == NULL) {
        return SC_ERR_NULL_ARG;
    }
    memset(scene, 0, sizeof *scene);
    (void)snprintf(scene->path, sizeof scene->path, "%s", kv->name);
    st = parse_scene(scene, kv, tool_kv);
    if (st != SC_OK) {
        set_msg(msg, msg_size, "%s", sc_kv_message(kv));
    }
    return st;
}

sc_status sim_scene_load(sim_scene *scene, const char *path, char *msg, size_t msg_size)
{
    sc_kv *kv, *tool_kv;
    sc_status st;
    if (scene == NULL || path == NULL) {
        return SC_ERR_NULL_ARG;
    }
    kv = malloc(sizeof *kv);
    tool_kv = malloc(sizeof *tool_kv);
    if (kv == NULL || tool_kv == NULL) {
        free(kv);
        free(tool_kv);
        set_msg(msg, msg_size, "%s: out of memory", path);
        return SC_ERR_IO;
    }
    st = sc_kv_load(kv, path);
    if (st != SC_OK) {
        set_msg(msg, msg_size, "%s", sc_kv_message(kv));
    } else {
        st = sim_scene_from_kv(scene, kv, tool_kv, msg, msg_size);
        if (st == SC_OK) {
            st = sc_kv_unused(kv, NULL);
            if (st != SC_OK) {
                set_msg(msg, msg_size, "%s", sc_kv_message(kv));
            }
        }
    }
    free(kv);
    free(tool_kv);
    return st;
}
