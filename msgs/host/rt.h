/*
 * msgs/host/rt.h - the real-time set-up of the two processes (bin/controller and
 * `host_sim serve`): the absolute sleep of their 1 kHz loops, signal handlers without SA_RESTART,
 * and the mlockall / SCHED_FIFO attempt with what it was granted. The clock itself is
 * link_now_ns (msgs/link/link.h: CLOCK_MONOTONIC, the time base of every stamp on the wire), so
 * that the link layer, which some tests build alone, needs nothing from here.
 *
 * Why here: both processes run the same kind of loop on the same clock, and firmware/ and
 * host_sim/ never depend on each other, so the OS side they share lives in msgs/host/ (see
 * docs/conventions.md). Host (OS) code: POSIX 2008 (<time.h>, <signal.h>, <sched.h>,
 * <sys/mman.h>); linked into libmsgslink.a, not into the bare-metal libmsgs.a. No globals: each
 * program keeps its own signal flags (a handler can reach nothing else) and its own rt_grant_t.
 * The messages about a refusal stay with the caller (each program words and records them).
 */
#ifndef MSGS_HOST_RT_H
#define MSGS_HOST_RT_H

#include <stdint.h>

/** Sleeps until link_now_ns() >= deadline_ns (clock_nanosleep, CLOCK_MONOTONIC, TIMER_ABSTIME; a
 *  deadline already past returns at once). Returns 0 when the deadline was reached, EINTR when a
 *  signal handler ran first (the callers re-check their stop flag and sleep again), or another
 *  clock_nanosleep error number (EINVAL cannot happen for deadline_ns < 2^63). */
int rt_sleep_until(uint64_t deadline_ns);

/** Installs handler for signal sig with sigaction: empty mask, no flags, so no SA_RESTART and a
 *  blocking call (rt_sleep_until, poll in the link) returns EINTR when it runs. handler must be
 *  async-signal-safe (store a volatile sig_atomic_t flag, nothing else). A failing sigaction
 *  (an invalid sig) is ignored, as both programs did before. */
void rt_on_signal(int sig, void (*handler)(int));

/** rt_on_signal for SIGINT and SIGTERM: the clean stop of both programs. */
void rt_on_stop_signals(void (*handler)(int));

/** What rt_setup was granted. An errno value of 0 means granted or not asked. */
typedef struct {
    int mlock_granted; /* mlockall(MCL_CURRENT) succeeded: 0 or 1 */
    int mlock_errno;   /* its errno when refused (ENOMEM, EPERM: RLIMIT_MEMLOCK), else 0 */
    int mlock_future_errno; /* errno of mlockall(MCL_FUTURE | MCL_ONFAULT) when refused (EINVAL:
                               a kernel before Linux 4.4; later mappings then stay pageable),
                               else 0 */
    int fifo_granted;  /* SCHED_FIFO at the priority asked for: 0 or 1 (0 when priority 0) */
    int fifo_errno;    /* sched_setscheduler's errno when refused (EPERM: no CAP_SYS_NICE or
                          RLIMIT_RTPRIO), else 0 */
} rt_grant_t;

/** The real-time attempt of a process, in this order: mlockall(MCL_CURRENT) (call it after the
 *  buffers of the run are allocated and touched, so they are pinned and resident), then
 *  mlockall(MCL_FUTURE | MCL_ONFAULT): a later mapping is locked page by page when first
 *  touched, so a page in use is never paged out, and an allocation that is never touched
 *  (liblcm allocates whatever size a received LCM fragment header announces, up to 2^28 bytes)
 *  takes neither memory nor time, where plain MCL_FUTURE would fault all of it in at once.
 *  Then, only for priority in 1..99, sched_setscheduler(0, SCHED_FIFO, priority). priority 0 (or any value
 *  <= 0) does not ask for SCHED_FIFO; values above 99 are refused by the kernel (EINVAL,
 *  recorded). Never fails as a whole: each refusal is recorded in *out (the process runs on with
 *  SCHED_OTHER and/or pageable memory, and the caller warns). Cost: two system calls. */
void rt_setup(int priority, rt_grant_t *out);

/** Pins every thread of the process that exists now (/proc/self/task: liblcm's receive thread
 *  too) to CPU cpu with sched_setaffinity, as cyclictest -a does; threads created later inherit
 *  it from their creator. Returns 0, or the errno of the first refusal (EINVAL: no such CPU
 *  online or cpu outside 0..CPU_SETSIZE-1; ENOENT: no /proc). Cost: one system call per thread. */
int rt_pin_cpu(int cpu);

#endif /* MSGS_HOST_RT_H */
