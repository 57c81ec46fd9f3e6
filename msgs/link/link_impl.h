/* msgs/link/link_impl.h - internal: the backends behind link.c. Not for users of the link. */
#ifndef MSGS_LINK_LINK_IMPL_H
#define MSGS_LINK_LINK_IMPL_H

#include "msgs/link/link.h"

int link_lcm_open(link_t *self, const char *provider, char *err, size_t err_len);
link_result_t link_lcm_send_cmd(link_t *self, const wire_cmd_t *cmd);
link_result_t link_lcm_send_state(link_t *self, const wire_state_t *state);
link_result_t link_lcm_send_status(link_t *self, const wire_status_t *status);
link_result_t link_lcm_send_timing(link_t *self, const wire_timing_t *timing);
link_result_t link_lcm_recv_cmd(link_t *self, wire_cmd_t *msg, int64_t timeout_us, link_rx_info_t *info);
link_result_t link_lcm_recv_state(link_t *self, wire_state_t *msg, int64_t timeout_us, link_rx_info_t *info);
void link_lcm_close(link_t *self);
int link_lcm_flush_inject(link_t *self);

int link_can_open(link_t *self, const char *url_rest, char *err, size_t err_len); /* IFNAME[?e2e=1|2] */
link_result_t link_can_send_cmd(link_t *self, const wire_cmd_t *cmd);
link_result_t link_can_send_state(link_t *self, const wire_state_t *state);
link_result_t link_can_recv_cmd(link_t *self, wire_cmd_t *msg, int64_t timeout_us, link_rx_info_t *info);
link_result_t link_can_recv_state(link_t *self, wire_state_t *msg, int64_t timeout_us, link_rx_info_t *info);
void link_can_close(link_t *self);
int link_can_flush_inject(link_t *self);

/* Count one E2E classification in the link stats. */
void link_count_e2e(link_t *self, e2e_status_t st);

#endif /* MSGS_LINK_LINK_IMPL_H */
