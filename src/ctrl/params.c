/*
 * The controller's parameters: defaults and range checks (see
 * docs/controller.md, "Configuration keys").
 */
#include <string.h>
#include "ctrl_internal.h"


void sc_ctrl_params_default(sc_ctrl_params *p)
{
    if (p == NULL) {
        return;
    }
    memset(p, 0, sizeof *p);
    p->period_us = 1000u;
    p->late_us = 500u;
    p->metric_length_m = (sc_real)0.1;
    p->gravity_mps2 = (sc_real)9.81;
    p->ft_sign = 1;
    p->force_gain_mps_per_n = (sc_real)0.0002;
    p->force_speed_max_mps = (sc_real)0.02;
    p->force_setpoint_n = (sc_real)5;
    p->contact_on_n = (sc_real)2;
    p->contact_off_n = (sc_real)0.5;
    p->contact_lost_cycles = 20u;
    p->contact_on_cycles = 5u;
    p->reapproach_travel_m = (sc_real)0.01;
    p->normal_gain_vel_per_s = (sc_real)5;
    p->normal_gain_force_per_s = (sc_real)2;
    p->normal_gain_multi_per_s = (sc_real)0;
    p->normal_speed_min_mps = (sc_real)0.002;
    p->normal_force_rate_max_nps = (sc_real)50;
    p->contact_stiffness_n_m = (sc_real)2e4;
    p->force_filter_hz = (sc_real)10;
    p->normal_speed_ratio_max = (sc_real)0.2;
    p->normal_deviation_max_rad = (sc_real)0.5;
    p->friction_coefficient = (sc_real)0.15;
    p->friction_damping_n_s_m = (sc_real)1e4;
    p->distance_gain_per_s = (sc_real)2;
    p->distance_rate_max_mps = (sc_real)0.02;
    p->dls_damping = (sc_real)0.01;
    p->speed_max_mps = (sc_real)0.1;
    p->rate_max_radps = (sc_real)0.5;
    p->joint_speed_max_radps = (sc_real)1.0;
    p->joint_margin_rad = (sc_real)0.05;
    p->joint_accel_max_radps2 = (sc_real)2;
    p->force_max_n = (sc_real)50;
    p->travel_max_m = (sc_real)0.2;
    p->speed_fault_factor = (sc_real)1.5;
    p->stale_cycles = 5u;
    p->crc_errors_max = 0u;
    p->counter_errors_max = 0u;
    p->task_counter_strict = 0;
    p->lockstep = 1;
    p->tare_cycles = 200u;
    p->tare_speed_max_radps = (sc_real)0.01;
    p->retract_distance_m = (sc_real)0.02;
    p->retract_speed_mps = (sc_real)0.01;
    p->tracking_error_max_radps = (sc_real)0.3;
    p->tracking_cycles = 100u;
}


sc_status sc_ctrl_params_check(const sc_ctrl_params *p, const char **field)
{
    sc_real t;
    if (field != NULL) {
        *field = NULL;
    }
    if (p == NULL) {
        return SC_ERR_NULL_ARG;
    }
    CTRL_REQUIRE(p->period_us >= 100u && p->period_us <= 100000u, "period_us");
    t = (sc_real)p->period_us * (sc_real)1e-6;
    CTRL_REQUIRE(p->late_us >= 1u && p->late_us <= 1000000u, "late_us");
    CTRL_REQUIRE(p->tool_point_override == 0 || p->tool_point_override == 1, "tool_point_m");
    CTRL_REQUIRE(cm_finite(p->tool_point_flange, 3u) && sc_v3_norm(p->tool_point_flange) <= (sc_real)2, "tool_point_m");
    CTRL_REQUIRE(cm_in_range(p->metric_length_m, (sc_real)0.001, (sc_real)10), "metric_length_m");
    CTRL_REQUIRE(cm_in_range(p->gravity_mps2, CM_ZERO, (sc_real)20), "gravity_mps2");
    CTRL_REQUIRE(p->ft_sign == 1 || p->ft_sign == -1, "ft_sign");
    CTRL_REQUIRE(cm_in_range(p->force_gain_mps_per_n, CM_ZERO, (sc_real)0.1), "force_gain_mps_per_n");
    CTRL_REQUIRE(cm_in_range(p->force_speed_max_mps, (sc_real)1e-6, CM_ONE), "force_speed_max_mps");
    CTRL_REQUIRE(cm_in_range(p->force_setpoint_n, CM_ZERO, (sc_real)327.67), "force_setpoint_n");
    CTRL_REQUIRE(cm_in_range(p->force_filter_hz, CM_ZERO, (sc_real)1e4), "force_filter_hz");
    CTRL_REQUIRE(cm_in_range(p->contact_on_n, (sc_real)0.01, (sc_real)300), "contact_on_n");
    CTRL_REQUIRE(cm_in_range(p->contact_off_n, CM_ZERO, (sc_real)300) && p->contact_off_n < p->contact_on_n,
            "contact_off_n");
    CTRL_REQUIRE(p->contact_lost_cycles >= 1u && p->contact_lost_cycles <= 100000u, "contact_lost_cycles");
    CTRL_REQUIRE(p->contact_on_cycles >= 1u && p->contact_on_cycles <= 100000u, "contact_on_cycles");
    CTRL_REQUIRE(cm_in_range(p->reapproach_travel_m, (sc_real)1e-4, CM_ONE), "reapproach_travel_m");
    CTRL_REQUIRE(cm_in_range(p->normal_gain_vel_per_s, CM_ZERO, (sc_real)1e4) && p->normal_gain_vel_per_s * t <= CM_ONE,
            "normal_gain_vel_per_s");
    CTRL_REQUIRE(cm_in_range(p->normal_gain_force_per_s, CM_ZERO, (sc_real)1e4) && p->normal_gain_force_per_s * t <= CM_ONE,
            "normal_gain_force_per_s");
    CTRL_REQUIRE(cm_in_range(p->normal_gain_multi_per_s, CM_ZERO, (sc_real)1e4) && p->normal_gain_multi_per_s * t <= CM_ONE,
            "normal_gain_multi_per_s");
    CTRL_REQUIRE(cm_in_range(p->normal_speed_min_mps, CM_ZERO, CM_ONE), "normal_speed_min_mps");
    CTRL_REQUIRE(cm_in_range(p->normal_force_rate_max_nps, CM_ZERO, (sc_real)1e5), "normal_force_rate_max_nps");
    CTRL_REQUIRE(cm_in_range(p->normal_speed_ratio_max, CM_ZERO, CM_ONE), "normal_speed_ratio_max");
    CTRL_REQUIRE(cm_in_range(p->contact_stiffness_n_m, CM_ZERO, (sc_real)1e9), "contact_stiffness_n_m");
    CTRL_REQUIRE(cm_in_range(p->normal_deviation_max_rad, (sc_real)0.001, SC_PI), "normal_deviation_max_rad");
    CTRL_REQUIRE(cm_in_range(p->friction_coefficient, CM_ZERO, (sc_real)2), "friction_coefficient");
    CTRL_REQUIRE(cm_in_range(p->friction_damping_n_s_m, CM_ONE, (sc_real)1e9), "friction_damping_n_s_m");
    CTRL_REQUIRE(cm_in_range(p->distance_gain_per_s, CM_ZERO, (sc_real)1e4) && p->distance_gain_per_s * t <= CM_ONE,
            "distance_gain_per_s");
    CTRL_REQUIRE(cm_in_range(p->distance_rate_max_mps, (sc_real)1e-6, CM_ONE), "distance_rate_max_mps");
    CTRL_REQUIRE(cm_in_range(p->dls_damping, CM_ZERO, CM_ONE), "dls_damping");
    CTRL_REQUIRE(cm_in_range(p->speed_max_mps, (sc_real)1e-4, (sc_real)2), "speed_max_mps");
    CTRL_REQUIRE(cm_in_range(p->rate_max_radps, (sc_real)1e-4, (sc_real)5), "rate_max_radps");
    CTRL_REQUIRE(cm_in_range(p->joint_speed_max_radps, (sc_real)1e-4, (sc_real)SC_PROTO_JOINT_CMD_QD_SAFE_MAX), "joint_speed_max_radps");
    CTRL_REQUIRE(cm_in_range(p->joint_margin_rad, CM_ZERO, CM_ONE), "joint_margin_rad");
    CTRL_REQUIRE(cm_in_range(p->joint_accel_max_radps2, (sc_real)0.01, (sc_real)1000), "joint_accel_max_radps2");
    CTRL_REQUIRE(cm_in_range(p->force_max_n, (sc_real)0.1, (sc_real)655.35), "force_max_n");
    CTRL_REQUIRE(p->force_setpoint_n <= p->force_max_n, "force_setpoint_n");
    CTRL_REQUIRE(cm_in_range(p->travel_max_m, (sc_real)1e-4, (sc_real)6.5535), "travel_max_m");
    CTRL_REQUIRE(cm_in_range(p->speed_fault_factor, CM_ONE, (sc_real)10), "speed_fault_factor");
    CTRL_REQUIRE(p->stale_cycles <= 1000u, "stale_cycles");
    CTRL_REQUIRE(p->crc_errors_max <= 65535u, "crc_errors_max");
    CTRL_REQUIRE(p->counter_errors_max <= 65535u, "counter_errors_max");
    CTRL_REQUIRE(p->task_counter_strict == 0 || p->task_counter_strict == 1, "task_counter_strict");
    CTRL_REQUIRE(p->lockstep == 0 || p->lockstep == 1, "lockstep");
    CTRL_REQUIRE(p->tare_cycles >= 1u && p->tare_cycles <= 100000u, "tare_cycles");
    CTRL_REQUIRE(cm_in_range(p->tare_speed_max_radps, (sc_real)1e-5, CM_ONE), "tare_speed_max_radps");
    CTRL_REQUIRE(cm_in_range(p->retract_distance_m, CM_ZERO, CM_ONE), "retract_distance_m");
    CTRL_REQUIRE(cm_in_range(p->retract_speed_mps, (sc_real)1e-5, p->speed_max_mps), "retract_speed_mps");
    CTRL_REQUIRE(cm_in_range(p->tracking_error_max_radps, (sc_real)1e-4, (sc_real)10), "tracking_error_max_radps");
    CTRL_REQUIRE(p->tracking_cycles <= 100000u, "tracking_cycles");
    return SC_OK;
}
