/* The ODE model of the arm, tool, sensor and contacts (see world.h). */
#include "world.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <ode/ode.h>

#include "ik.h"
#include "sensor.h"
#include "simmath.h"

#if !defined(dDOUBLE)
#error "seamctl-sim needs ODE built in double precision (dDOUBLE)"
#endif

/* Cylinder radii used for the link inertias (m). */
#define LINK_RADIUS_ARM 0.06
#define LINK_RADIUS_WRIST 0.045
/* Shortest cylinder used for a link inertia (m). */
#define LINK_MIN_LENGTH 0.1

struct sim_world {
    sim_scene scene;
    sc_arm arm;
    dWorldID world;
    dJointGroupID contacts;
    dBodyID link[SC_ARM_JOINTS];
    dBodyID tool;
    dJointID hinge[SC_ARM_JOINTS];
    dJointID fixed;
    dJointFeedback hinge_fb[SC_ARM_JOINTS];
    dJointFeedback fixed_fb;
    dJointFeedback contact_fb[SIM_MAX_CONTACTS];
    sim_contact_geom geom[SIM_MAX_CONTACTS];
    unsigned geom_count;
    double q0[SC_ARM_JOINTS];        /* encoder offsets: joint angles at build time */
    double raw_prev[SC_ARM_JOINTS];  /* last raw hinge angle, for unwrapping */
    double q[SC_ARM_JOINTS];         /* unwrapped encoder angles */
    double cmd[SC_ARM_JOINTS];       /* commanded velocities */
    int stuck[SC_ARM_JOINTS];
    sim_sensor sensor;
    sim_state state;
};

static unsigned ode_users;

static void frame_to_ode(const sc_frame *f, dMatrix3 r)
{
    int i, j;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            r[i * 4 + j] = f->rot[i][j];
        }
        r[i * 4 + 3] = 0.0;
    }
}

/* Pose of a body's frame: rotation and position of its origin (the COM). */
static void body_pose(dBodyID b, double rot[3][3], double pos[3])
{
    const dReal *r = dBodyGetRotation(b);
    const dReal *p = dBodyGetPosition(b);
    int i, j;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            rot[i][j] = r[i * 4 + j];
        }
        pos[i] = p[i];
    }
}

/* Inertia of a solid cylinder of mass m, radius r, length l along unit u (body axes). */
static void cylinder_inertia(double m, double r, double l, const double u[3], double inertia[3][3])
{
    const double ia = 0.5 * m * r * r;
    const double ip = m * (3.0 * r * r + l * l) / 12.0;
    int i, j;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            inertia[i][j] = (i == j ? ip : 0.0) + (ia - ip) * u[i] * u[j];
        }
    }
}

static void set_mass(dBodyID b, double m, double inertia[3][3])
{
    dMass mass;
    dMassSetZero(&mass);
    dMassSetParameters(&mass, m, 0.0, 0.0, 0.0, inertia[0][0], inertia[1][1], inertia[2][2], inertia[0][1],
                       inertia[0][2], inertia[1][2]);
    dBodySetMass(b, &mass);
}

unsigned sim_contacts_compute(const sim_scene *scene, const double (*centres)[3], unsigned n, double radius,
                              sim_contact_geom *out, unsigned max)
{
    unsigned v, s, count = 0;
    for (v = 0; v < n; ++v) {
        for (s = 0; s < scene->surface_count; ++s) {
            sim_surface_hit hit;
            if (!sim_surface_query(&scene->surface[s], centres[v], &hit)) {
                continue;
            }
            if (hit.distance_m < radius && count < max) {
                sim_contact_geom *g = &out[count++];
                g->vertex = v;
                g->surface = s;
                g->depth_m = radius - hit.distance_m;
                sc_v3_copy(hit.point, g->point);
                sc_v3_copy(hit.normal, g->normal);
            }
        }
    }
    return count;
}

/* Vertex sphere centres in the base frame, from the tool body. */
static void vertex_centres(const sim_world *w, double centres[SIM_MAX_VERTICES][3])
{
    double rot[3][3], pos[3];
    unsigned v;
    body_pose(w->tool, rot, pos);
    for (v = 0; v < w->scene.tool.vertex_count; ++v) {
        double rel[3], d[3];
        sc_v3_sub(w->scene.tool.vertex_m[v], w->scene.tool.com_m, rel);
        sc_m3_mul_v(SM_C(rot), rel, d);
        sc_v3_axpy(pos, 1.0, d, centres[v]);
    }
}

static void make_contacts(sim_world *w, double h)
{
    double centres[SIM_MAX_VERTICES][3];
    unsigned i;
    dJointGroupEmpty(w->contacts);
    vertex_centres(w, centres);
    w->geom_count = sim_contacts_compute(&w->scene, (const double (*)[3])centres, w->scene.tool.vertex_count,
                                         w->scene.tool.radius_m, w->geom, SIM_MAX_CONTACTS);
    for (i = 0; i < w->geom_count; ++i) {
        const sim_contact_geom *g = &w->geom[i];
        const sim_surface *s = &w->scene.surface[g->surface];
        const double hk = h * s->stiffness_n_m;
        dContact c;
        dJointID j;
        memset(&c, 0, sizeof c);
        c.surface.mode = dContactSoftERP | dContactSoftCFM;
        if (s->friction > 0.0) {
            /* Coulomb pyramid (bound mu N), regularised: below the bound the
             * tangential force is c_t times the sliding speed (ODE's
             * force-dependent slip, slip = 1 / c_t), so it is unique even
             * though the velocity-servoed arm is kinematically rigid */
            c.surface.mode |= dContactApprox1 | dContactSlip1 | dContactSlip2;
            c.surface.slip1 = 1.0 / s->friction_damping_n_s_m;
            c.surface.slip2 = c.surface.slip1;
            /* The pyramid bounds each friction direction on its own, so
             * with ODE's arbitrary tangent axes a contact sliding fast along
             * one axis still gets the viscous c_t v of the other: a friction
             * force up to sqrt(2) mu N, not opposite the sliding velocity.
             * Aligning the first direction with the sliding velocity makes
             * it Coulomb's: mu N against the slip (the second axis has no
             * slip, so no force), and c_t v below the bound as before. */
            {
                dVector3 vel;
                double vt[3], vn;
                dBodyGetPointVel(w->tool, g->point[0], g->point[1], g->point[2], vel);
                vn = vel[0] * g->normal[0] + vel[1] * g->normal[1] + vel[2] * g->normal[2];
                vt[0] = vel[0] - vn * g->normal[0];
                vt[1] = vel[1] - vn * g->normal[1];
                vt[2] = vel[2] - vn * g->normal[2];
                vn = sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]);
                if (vn > 1e-9) {
                    c.surface.mode |= dContactFDir1;
                    c.fdir1[0] = vt[0] / vn;
                    c.fdir1[1] = vt[1] / vn;
                    c.fdir1[2] = vt[2] / vn;
                }
            }
        }
        c.surface.mu = s->friction;
        c.surface.soft_erp = hk / (hk + s->damping_n_s_m);
        c.surface.soft_cfm = 1.0 / (hk + s->damping_n_s_m);
        c.geom.pos[0] = g->point[0];
        c.geom.pos[1] = g->point[1];
        c.geom.pos[2] = g->point[2];
        c.geom.normal[0] = g->normal[0];
        c.geom.normal[1] = g->normal[1];
        c.geom.normal[2] = g->normal[2];
        c.geom.depth = g->depth_m;
        j = dJointCreateContact(w->world, w->contacts, &c);
        dJointAttach(j, w->tool, NULL);
        memset(&w->contact_fb[i], 0, sizeof w->contact_fb[i]);
        dJointSetFeedback(j, &w->contact_fb[i]);
    }
}

static void apply_drives(sim_world *w, double h)
{
    unsigned i;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        double v = w->cmd[i];
        const double q = w->q[i];
        if (w->stuck[i]) {
            v = 0.0;
        }
        if (q <= w->arm.q_min_rad[i] && v < 0.0) {
            v = 0.0;
        } else if (q >= w->arm.q_max_rad[i] && v > 0.0) {
            v = 0.0;
        } else if (q + v * h < w->arm.q_min_rad[i]) {
            v = (w->arm.q_min_rad[i] - q) / h;
        } else if (q + v * h > w->arm.q_max_rad[i]) {
            v = (w->arm.q_max_rad[i] - q) / h;
        }
        w->state.qd_cmd_rad_s[i] = v;
        dJointSetHingeParam(w->hinge[i], dParamVel, v);
        dJointSetHingeParam(w->hinge[i], dParamFMax, w->arm.torque_max_nm[i]);
    }
}

static void read_encoders(sim_world *w)
{
    unsigned i;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        const double raw = dJointGetHingeAngle(w->hinge[i]);
        double d = raw - w->raw_prev[i];
        if (d > SC_PI) {
            d -= 2.0 * SC_PI;
        } else if (d < -SC_PI) {
            d += 2.0 * SC_PI;
        }
        w->raw_prev[i] = raw;
        w->q[i] += d;
    }
}

/* Fill w->state from the bodies and the feedback of the last physics step. */
static void update_state(sim_world *w)
{
    sim_state *st = &w->state;
    const sim_tool *tool = &w->scene.tool;
    double rot[3][3], pos[3], d[3];
    unsigned i, v;
    uint8_t flags = 0;

    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        dVector3 anchor, axis;
        const dJointFeedback *fb = &w->hinge_fb[i];
        const dReal *c1 = dBodyGetPosition(w->link[i]);
        double arm_[3], f1[3], m[3];
        st->q_rad[i] = w->q[i];
        st->qd_rad_s[i] = dJointGetHingeAngleRate(w->hinge[i]);
        dJointGetHingeAnchor(w->hinge[i], anchor);
        dJointGetHingeAxis(w->hinge[i], axis);
        arm_[0] = c1[0] - anchor[0];
        arm_[1] = c1[1] - anchor[1];
        arm_[2] = c1[2] - anchor[2];
        f1[0] = fb->f1[0];
        f1[1] = fb->f1[1];
        f1[2] = fb->f1[2];
        sc_v3_cross(arm_, f1, m);
        st->tau_nm[i] = axis[0] * (fb->t1[0] + m[0]) + axis[1] * (fb->t1[1] + m[1]) + axis[2] * (fb->t1[2] + m[2]);
        if (fabs(st->tau_nm[i]) >= 0.999 * w->arm.torque_max_nm[i]) {
            flags |= SIM_LIMIT_TORQUE;
        }
        if (st->q_rad[i] <= w->arm.q_min_rad[i] + 1e-9 || st->q_rad[i] >= w->arm.q_max_rad[i] - 1e-9) {
            flags |= SIM_LIMIT_JOINT;
        }
    }
    st->limit_flags = flags;

    /* flange: link 6 body axes are DH frame 6; its origin is the COM */
    body_pose(w->link[SC_ARM_JOINTS - 1u], rot, pos);
    memcpy(st->flange.rot, rot, sizeof rot);
    sc_m3_mul_v(SM_C(rot), w->arm.com_m[SC_ARM_JOINTS - 1u], d);
    sc_v3_sub(pos, d, st->flange.origin);
    sc_frame_compose(&st->flange, &tool->tcp, &st->tcp);
    sc_frame_compose(&st->flange, &tool->sensor, &st->sensor);

    /* sensor: the wrench the tool exerts on the sensor = -(joint wrench on the tool) */
    {
        const dJointFeedback *fb = &w->fixed_fb;
        const dReal *ct = dBodyGetPosition(w->tool);
        double f[3] = {-fb->f1[0], -fb->f1[1], -fb->f1[2]};
        double mt[3] = {-fb->t1[0], -fb->t1[1], -fb->t1[2]};
        double lever[3] = {ct[0] - st->sensor.origin[0], ct[1] - st->sensor.origin[1], ct[2] - st->sensor.origin[2]};
        double m[3], fs[3], ms[3];
        sc_v3_cross(lever, f, m);
        sc_v3_axpy(mt, 1.0, m, m);
        sc_m3_tmul_v(SM_C(st->sensor.rot), f, fs);
        sc_m3_tmul_v(SM_C(st->sensor.rot), m, ms);
        for (i = 0; i < 3u; ++i) {
            st->wrench_true[i] = fs[i];
            st->wrench_true[i + 3u] = ms[i];
        }
        st->sensor_status = sim_sensor_sample(&w->sensor, st->wrench_true, st->wrench_meas);
    }

    /* vertices: the geometry of the last physics step and its contact forces */
    {
        double centres[SIM_MAX_VERTICES][3];
        double best_depth[SIM_MAX_VERTICES];
        st->vertex_count = tool->vertex_count;
        /* centres before the step are not kept; report the geometry the contacts used and,
         * for free vertices, the nearest surface at the current pose */
        vertex_centres(w, centres);
        for (v = 0; v < tool->vertex_count; ++v) {
            sim_vertex_truth *t = &st->vertex[v];
            unsigned s;
            double best = HUGE_VAL;
            memset(t, 0, sizeof *t);
            t->surface = -1;
            best_depth[v] = 0.0;
            sc_v3_copy(centres[v], t->centre);
            for (s = 0; s < w->scene.surface_count; ++s) {
                sim_surface_hit hit;
                if (sim_surface_query(&w->scene.surface[s], centres[v], &hit) && hit.distance_m < best) {
                    best = hit.distance_m;
                    t->surface = (int)s;
                    sc_v3_copy(hit.point, t->point);
                    sc_v3_copy(hit.normal, t->normal);
                    t->distance_m = hit.distance_m - tool->radius_m;
                }
            }
        }
        for (i = 0; i < w->geom_count; ++i) {
            const sim_contact_geom *g = &w->geom[i];
            sim_vertex_truth *t = &st->vertex[g->vertex];
            const dJointFeedback *fb = &w->contact_fb[i];
            if (t->contact) {
                t->others++;
                if (!(g->depth_m > best_depth[g->vertex])) {
                    continue;
                }
            }
            t->contact = 1;
            best_depth[g->vertex] = g->depth_m;
            t->surface = (int)g->surface;
            sc_v3_copy(g->point, t->point);
            sc_v3_copy(g->normal, t->normal);
            t->distance_m = -g->depth_m;
            t->force_n = fb->f1[0] * g->normal[0] + fb->f1[1] * g->normal[1] + fb->f1[2] * g->normal[2];
        }
    }
}

static void physics_step(sim_world *w)
{
    const double h = w->scene.step_s / (double)w->scene.substeps;
    unsigned k;
    for (k = 0; k < w->scene.substeps; ++k) {
        apply_drives(w, h);
        make_contacts(w, h);
        dWorldStep(w->world, h);
        read_encoders(w);
    }
}

static void set_msg(char *msg, size_t size, const char *text)
{
    if (msg != NULL && size > 0u) {
        (void)snprintf(msg, size, "%s", text);
    }
}

sc_status sim_world_create(const sim_scene *scene, sim_world **out, char *msg, size_t msg_size)
{
    sim_world *w;
    sc_frame target, inv, links[SC_ARM_JOINTS], flange;
    sim_ik_report rep;
    sc_status st;
    unsigned i;
    if (scene == NULL || out == NULL) {
        return SC_ERR_NULL_ARG;
    }
    *out = NULL;
    w = calloc(1, sizeof *w);
    if (w == NULL) {
        set_msg(msg, msg_size, "out of memory");
        return SC_ERR_IO;
    }
    w->scene = *scene;
    sc_arm_ur5e(&w->arm);

    /* start joint angles */
    if (scene->start_frame == SIM_START_TOOL) {
        sc_frame_inverse(&scene->tool.tcp, &inv);
        sc_frame_compose(&scene->start_pose, &inv, &target);
    } else {
        target = scene->start_pose;
    }
    st = sim_ik_solve(&w->arm, &target, scene->seed_rad, scene->ik_iterations, w->q0, &rep);
    if (st != SC_OK) {
        char text[512];
        if (st == SC_ERR_BAD_PARAM) {
            (void)snprintf(text, sizeof text,
                           "%s: [start] pose reached only outside the joint limits (q = %.3f %.3f %.3f %.3f %.3f %.3f "
                           "rad); give another start.seed_deg",
                           scene->path, w->q0[0], w->q0[1], w->q0[2], w->q0[3], w->q0[4], w->q0[5]);
        } else {
            (void)snprintf(text, sizeof text,
                           "%s: [start] pose unreachable: after %u IK iterations from the seed the flange is still "
                           "%.3g m and %.3g rad away (outside the workspace, or give start.seed_deg closer to it)",
                           scene->path, rep.iterations, rep.position_err_m, rep.rotation_err_rad);
        }
        set_msg(msg, msg_size, text);
        free(w);
        return st;
    }
    memcpy(w->q, w->q0, sizeof w->q);
    (void)sc_kin_fk(&w->arm, w->q0, &flange, links);

    if (ode_users++ == 0u) {
        (void)dInitODE2(0);
    }
    w->world = dWorldCreate();
    w->contacts = dJointGroupCreate(0);
    dWorldSetGravity(w->world, scene->gravity[0], scene->gravity[1], scene->gravity[2]);
    dWorldSetERP(w->world, 0.2);
    dWorldSetCFM(w->world, 1e-10);
    dWorldSetContactSurfaceLayer(w->world, 0.0);
    dWorldSetContactMaxCorrectingVel(w->world, dInfinity);
    dWorldSetAutoDisableFlag(w->world, 0);

    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        const sc_frame *f = &links[i];
        const double a = w->arm.a_m[i], d = w->arm.d_m[i], al = w->arm.alpha_rad[i];
        double u[3] = {-a, -d * sin(al), -d * cos(al)}; /* frame i origin seen from frame i+1 */
        double len = sv_normalize(u), inertia[3][3], com[3];
        dMatrix3 r;
        if (len < 1e-6) {
            u[0] = 0.0;
            u[1] = 0.0;
            u[2] = 1.0;
        }
        if (len < LINK_MIN_LENGTH) {
            len = LINK_MIN_LENGTH;
        }
        cylinder_inertia(w->arm.mass_kg[i], i < 3u ? LINK_RADIUS_ARM : LINK_RADIUS_WRIST, len, u, inertia);
        w->link[i] = dBodyCreate(w->world);
        set_mass(w->link[i], w->arm.mass_kg[i], inertia);
        sc_frame_point(f, w->arm.com_m[i], com);
        dBodySetPosition(w->link[i], com[0], com[1], com[2]);
        frame_to_ode(f, r);
        dBodySetRotation(w->link[i], r);
    }
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        /* joint i turns about z of DH frame i (the base for i = 0) through its origin */
        const double o[3] = {i == 0u ? 0.0 : links[i - 1u].origin[0], i == 0u ? 0.0 : links[i - 1u].origin[1],
                             i == 0u ? 0.0 : links[i - 1u].origin[2]};
        const double z[3] = {i == 0u ? 0.0 : links[i - 1u].rot[0][2], i == 0u ? 0.0 : links[i - 1u].rot[1][2],
                             i == 0u ? 1.0 : links[i - 1u].rot[2][2]};
        w->hinge[i] = dJointCreateHinge(w->world, NULL);
        dJointAttach(w->hinge[i], w->link[i], i == 0u ? NULL : w->link[i - 1u]);
        dJointSetHingeAnchor(w->hinge[i], o[0], o[1], o[2]);
        dJointSetHingeAxis(w->hinge[i], z[0], z[1], z[2]);
        dJointSetFeedback(w->hinge[i], &w->hinge_fb[i]);
        w->raw_prev[i] = dJointGetHingeAngle(w->hinge[i]);
    }
    {
        const sim_tool *t = &scene->tool;
        double inertia[3][3] = {{t->inertia_kgm2[0], 0.0, 0.0}, {0.0, t->inertia_kgm2[1], 0.0},
                                {0.0, 0.0, t->inertia_kgm2[2]}};
        double com[3];
        dMatrix3 r;
        w->tool = dBodyCreate(w->world);
        set_mass(w->tool, t->mass_kg, inertia);
        sc_frame_point(&flange, t->com_m, com);
        dBodySetPosition(w->tool, com[0], com[1], com[2]);
        frame_to_ode(&flange, r);
        dBodySetRotation(w->tool, r);
        w->fixed = dJointCreateFixed(w->world, NULL);
        dJointAttach(w->fixed, w->tool, w->link[SC_ARM_JOINTS - 1u]);
        dJointSetFixed(w->fixed);
        dJointSetFeedback(w->fixed, &w->fixed_fb);
    }
    sim_sensor_init(&w->sensor, &scene->sensor, scene->step_s);

    /* settling step with the drives holding still: step 0 gets a sensor reading */
    physics_step(w);
    update_state(w);
    w->state.step = 0;
    w->state.time_s = 0.0;
    *out = w;
    return SC_OK;
}

void sim_world_destroy(sim_world *w)
{
    if (w == NULL) {
        return;
    }
    dJointGroupDestroy(w->contacts);
    dWorldDestroy(w->world);
    if (ode_users > 0u && --ode_users == 0u) {
        dCloseODE();
    }
    free(w);
}

const sc_arm *sim_world_arm(const sim_world *w)
{
    return &w->arm;
}

const sim_scene *sim_world_scene(const sim_world *w)
{
    return &w->scene;
}

void sim_world_command(sim_world *w, const double qd_rad_s[SC_ARM_JOINTS])
{
    unsigned i;
    for (i = 0; i < SC_ARM_JOINTS; ++i) {
        double v = qd_rad_s[i];
        const double lim = w->arm.qd_max_rad_s[i];
        if (!isfinite(v)) {
            v = 0.0;
        }
        if (v > lim) {
            v = lim;
        } else if (v < -lim) {
            v = -lim;
        }
        w->cmd[i] = v;
    }
}

void sim_world_stick_joint(sim_world *w, unsigned j)
{
    if (j < SC_ARM_JOINTS) {
        w->stuck[j] = 1;
    }
}

void sim_world_step(sim_world *w)
{
    physics_step(w);
    update_state(w);
    w->state.step++;
    w->state.time_s = (double)w->state.step * w->scene.step_s;
}

const sim_state *sim_world_state(const sim_world *w)
{
    return &w->state;
}
