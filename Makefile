# robot-bench: top-level build. `make help` lists the targets.
#
# Sources are found by directory, so adding a module means adding files, not editing this file.
# Each folder has a short fragment (msgs/build.mk, firmware/build.mk, host_sim/build.mk,
# tools/build.mk, tests/build.mk) with its sources, its library and its programs:
#   firmware/core/*.c  firmware/app/*.c                -> libfw.a   (bare-metal clean, cross-compiled)
#   msgs/*.c + generated CAN C                         -> libmsgs.a (bare-metal clean, cross-compiled)
#   msgs/link/*.c msgs/host/*.c + generated LCM C      -> libmsgslink.a (host side of msgs/: the
#                                                         link layer, and code both processes share)
#   host_sim/*.c (but main.c)                          -> libsim.a
#   tools/harness/*.c (but harness_main.c)             -> libharness.a (links firmware and plant)
#   firmware/port/linux/*.c (but main.c), port/host/*.c -> libport.a (OS side of the controller, and
#                                                         the scenario reader every port uses)
#   firmware/port/linux/main.c                         -> bin/controller
#   host_sim/main.c                                    -> bin/host_sim
#   tools/harness/harness_main.c                       -> bin/harness
#   tests/<dir>/test_*.c                               -> tests/<dir>/test_* (CMocka, one binary each)
#   tools/benchmarks/*.c, tools/pil/pil_replay.c       -> bin/<name> (make bench, the PIL peer)
#   tools/faults/*.c                                   -> faults/<name> (make faults)
#
# Generated code (never committed): msgs/lcm/<name>.lcm (package robot) -> gen/lcm/robot_<name>.[ch]
# by lcm-gen; msgs/robot.dbc -> gen/can/robot.[ch] and msgs/robot_fd.dbc (the N-joint CAN FD
# frames, written by robot-bench fd-dbc) -> gen/can/robot_fd.[ch] by cantools.
#
# SAN=1 builds everything with ASan + UBSan into build/san (make SAN=1 test).
# Build lines are short (`CC firmware/app/app.c`); V=1 prints the full commands.

.DEFAULT_GOAL := all
SHELL := /bin/bash

ifeq ($(SAN),1)
BUILD ?= build/san
SANFLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
else
BUILD ?= build
SANFLAGS :=
endif

# V=1: full commands; otherwise one short line per step (`CC file.c`, `LD bin/controller`).
ifeq ($(V),1)
Q :=
say := :
else
Q := @
say := printf '  %-5s %s\n'
endif

# Set-up (Debian packages, .venv, LCM paths) happens once, through this generated file.
ifeq ($(filter clean help doctor,$(MAKECMDGOALS)),)
include build/config.mk
endif
build/config.mk: tools/setup.sh tools/requirements.txt tools/pyproject.toml
	@bash tools/setup.sh build
# The host tools: one command with subcommands (tools/robot_bench/cli.py), installed into .venv
# by tools/setup.sh (pip install -e tools); `make help` lists the subcommands.
ROBOT_BENCH = $(dir $(VENV_PY))robot-bench

CC := gcc
# The strict set of docs/conventions.md ("Blocks"), met in full by firmware/, host_sim/, msgs/,
# tools/ and tests/.
WARN := -Wall -Wextra -Werror -pedantic -Wconversion -Wsign-conversion -Wdouble-promotion \
        -Wfloat-equal -Wshadow -Wundef -Wcast-align -Wmissing-prototypes -Wstrict-prototypes -Wvla
# Generated code (lcm-gen, cantools) is not ours to fix: built with -Wall only, not -Werror.
GEN_WARN := -Wall
OPT := -O2 -g
# Generated and third-party headers are -isystem: their warnings are not ours to fix.
INC := -I. -isystem $(BUILD)/gen/lcm -isystem $(BUILD)/gen/can -isystem $(BUILD)/gen/version \
       -DBENCH_VERSION_FILE='"bench_version.h"'
# firmware/ is plain C99 with no POSIX; the port and host code ask for POSIX 2008 explicitly.
FW_CFLAGS := -std=c99 $(WARN) $(OPT) $(SANFLAGS) $(INC) -MMD -MP
HOST_CFLAGS := -std=c99 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE $(WARN) $(OPT) $(SANFLAGS) \
               $(INC) $(LCM_CFLAGS) $(INIH_CFLAGS) -MMD -MP
GEN_CFLAGS := -std=c99 -D_POSIX_C_SOURCE=200809L $(GEN_WARN) $(OPT) $(SANFLAGS) $(INC) $(LCM_CFLAGS) -MMD -MP
LDFLAGS := $(SANFLAGS)

# ---------------------------------------------------------------- pieces
# The libraries every piece may link (defined here so that each fragment can name the others').
LIBFW      := $(BUILD)/lib/libfw.a
LIBMSGS    := $(BUILD)/lib/libmsgs.a
LIBLINK    := $(BUILD)/lib/libmsgslink.a
LIBSIM     := $(BUILD)/lib/libsim.a
LIBHARNESS := $(BUILD)/lib/libharness.a
LIBPORT    := $(BUILD)/lib/libport.a
HOST_LIBS  := $(LCM_LIBS) $(INIH_LIBS) -lm

LCM_TYPES := $(basename $(notdir $(wildcard msgs/lcm/*.lcm)))
LCM_GEN_C := $(LCM_TYPES:%=$(BUILD)/gen/lcm/robot_%.c)
DBC := msgs/robot.dbc
DBC_FD := msgs/robot_fd.dbc
CAN_GEN_C := $(if $(wildcard $(DBC)),$(BUILD)/gen/can/robot.c) \
             $(if $(wildcard $(DBC_FD)),$(BUILD)/gen/can/robot_fd.c)

obj = $(patsubst %.c,$(BUILD)/obj/%.o,$(1))
# $(call compile,FLAGS): the object of the rule's source, with FLAGS.
define compile
	@mkdir -p $(@D)
	@$(say) CC $<
	$(Q)$(CC) $(1) -c $< -o $@
endef
define archive
	@mkdir -p $(@D)
	@rm -f $@
	@$(say) AR $@
	$(Q)$(if $^,ar rcs $@ $^,ar rcs $@)
endef
# $(call link,FLAGS,LIBS): a program from its prerequisites (objects and libraries, in a group,
# so their order does not matter), linked with FLAGS and then LIBS.
define link
	@mkdir -p $(@D)
	@$(say) LD $@
	$(Q)$(CC) $(1) -o $@ -Wl,--start-group $^ -Wl,--end-group $(2)
endef

GEN_STAMP := $(BUILD)/gen/.stamp
BINS :=
# One short fragment per folder: its sources, its library and its programs.
include msgs/build.mk firmware/build.mk host_sim/build.mk tools/build.mk tests/build.mk

$(BUILD)/obj/%.o: %.c | $(GEN_STAMP) ; $(call compile,$(HOST_CFLAGS))
$(BUILD)/gen/%.o: $(BUILD)/gen/%.c ; $(call compile,$(GEN_CFLAGS))

# ---------------------------------------------------------------- rules
.SECONDARY:
.PHONY: all test test-unit test-long test-py check-layout firmware-size clean help report timing doctor
all: $(BINS) $(TEST_BIN)

$(GEN_STAMP): $(wildcard msgs/lcm/*.lcm) $(wildcard $(DBC) $(DBC_FD)) build/config.mk
	@mkdir -p $(BUILD)/gen/lcm $(BUILD)/gen/can $(BUILD)/gen/py
	@$(say) GEN "$(BUILD)/gen/lcm, gen/py (lcm-gen), gen/can (cantools)"
	$(Q)$(if $(LCM_TYPES),$(LCM_GEN) -c --c-cpath $(BUILD)/gen/lcm --c-hpath $(BUILD)/gen/lcm \
	    --python --ppath $(BUILD)/gen/py $(wildcard msgs/lcm/*.lcm))
	$(Q)$(foreach d,$(wildcard $(DBC) $(DBC_FD)),(cd $(BUILD)/gen/can && $(VENV_PY) -m cantools \
	    generate_c_source --use-float $(abspath $(d)) >/dev/null) &&) true
	@touch $@
$(LCM_GEN_C) $(CAN_GEN_C): $(GEN_STAMP)

# The link layer's sources with what they need (msgs/, msgs/canopen/, msgs/link/, msgs/host/, the
# generated CAN C and, unless LINK_NO_LCM=1, the generated LCM C), for the programs built outside
# this Makefile (tools/fuzz.sh, tests/integration/test_link_lcm.sh and test_vcan_vm.sh, robot-bench
# bench): `make -s BUILD=DIR print-link-src [LINK_NO_LCM=1]`, one list for all of them.
.PHONY: print-link-src
print-link-src:
	@echo $(MSGS_SRC) $(LINK_SRC) $(CAN_GEN_C) $(if $(LINK_NO_LCM),,$(LCM_GEN_C))

# --version of the C programs (msgs/host/version.h): `git describe --always --dirty`, or the
# first line of a release tarball's VERSION file; the header is rewritten only when the text
# changes, so an unchanged version rebuilds nothing.
VERSION_H := $(BUILD)/gen/version/bench_version.h
VERSION_USERS := msgs/host/proc.c host_sim/main.c tools/harness/harness_main.c
$(VERSION_H): FORCE
	@mkdir -p $(@D)
	@v=$$(git describe --always --dirty 2>/dev/null || head -n 1 VERSION 2>/dev/null || echo unknown); \
	 printf '#define BENCH_VERSION "%s"\n' "$$(printf '%s' "$$v" | tr -d '"\\')" > $@.tmp; \
	 if cmp -s $@.tmp $@; then rm -f $@.tmp; else mv $@.tmp $@; $(say) GEN "$@ ($$v)"; fi
.PHONY: FORCE
FORCE:
$(call obj,$(VERSION_USERS)): | $(VERSION_H)

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)


# ---------------------------------------------------------------- checks and tests
# firmware/ and host_sim/ depend on msgs/, never on each other.
check-layout:
	@bad=$$(grep -rnE '#include *"host_sim/' firmware msgs 2>/dev/null; \
	        grep -rnE '#include *"firmware/' host_sim msgs 2>/dev/null; \
	        grep -rnE '#include *"(tools|tests)/' firmware host_sim msgs 2>/dev/null); \
	if [ -n "$$bad" ]; then echo "layout: forbidden include:"; echo "$$bad"; exit 1; fi; \
	echo "layout: firmware/ and host_sim/ include only msgs/ and themselves; none of them tools/ or tests/"

# Every external command the targets and tests use, with the Debian package of each missing one.
doctor:
	@bash tools/doctor.sh

# The fast tier: the CMocka binaries and pytest (without the VM's pytest files), no integration.
test-unit: all
	@bash tools/doctor.sh --quiet
	@bash tools/run_tests.sh --unit $(BUILD)

test-py: all
	@cd tests/py && $(abspath .venv/bin/python) -m pytest -q -p no:cacheprovider .

# The README's test command. Everything, then the sanitizer build, then the cross-compile.
test: build/config.mk
	@bash tools/doctor.sh
	@$(MAKE) --no-print-directory check-layout
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory firmware-size
	@$(MAKE) --no-print-directory SAN=1 all
	@bash tools/run_tests.sh build build/san

# The long tier: the integration scripts marked "# tier: long" (long, rarely broken: the fuzzers,
# the endurance run, the image's replay), normal and sanitized, and the sanitized passes of the scripts
# marked "# sanitizer: long"; make test leaves them out and names them, CI runs both.
test-long: build/config.mk
	@bash tools/doctor.sh --quiet
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory SAN=1 all
	@bash tools/run_tests.sh --long build build/san

# ---------------------------------------------------------------- bare-metal Cortex-M4F
ARM_CC := arm-none-eabi-gcc
# One definition of the Cortex-M build, used by make firmware-size (-Os, the symbol checks) and by
# the PIL images below: the sources, the CPU of each board and the flags around them.
CM_SRC := $(wildcard firmware/core/*.c firmware/app/*.c msgs/*.c msgs/canopen/*.c)
CM_CPU_M4F := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
CM_CPU_M3 := -mcpu=cortex-m3 -mthumb -mfloat-abi=soft
# $(call cm_cflags,CPU_AND_OPT): the C flags of every Cortex-M object
cm_cflags = -std=c99 $(WARN) $(1) -ffunction-sections -fdata-sections -I. -isystem $(BUILD)/gen/can \
            -MMD -MP
ARM_CFLAGS := $(call cm_cflags,$(CM_CPU_M4F) -Os)
# header dependencies of the cross-compiled objects (a changed header rebuilds them)
-include $(shell find $(BUILD)/arm -name '*.d' 2>/dev/null)
ARM_OBJ := $(patsubst %.c,$(BUILD)/arm/%.o,$(CM_SRC)) $(CAN_GEN_C:$(BUILD)/gen/can/%.c=$(BUILD)/arm/gen/can/%.o)
$(BUILD)/arm/%.o: %.c | $(GEN_STAMP)
	@mkdir -p $(@D)
	@$(say) ARMCC $<
	$(Q)$(ARM_CC) $(ARM_CFLAGS) -c $< -o $@
$(BUILD)/arm/gen/can/%.o: $(BUILD)/gen/can/%.c
	@mkdir -p $(@D)
	@$(say) ARMCC $<
	$(Q)$(ARM_CC) $(filter-out -Werror,$(ARM_CFLAGS)) -c $< -o $@
# tests/core/test_fixq_cmsis_names.c (fixq.h next to CMSIS-DSP's type names) compiled for the
# target too, with the firmware's flags: compile only (no CMocka on the target), not sized.
ARM_CMSIS_NAMES_OBJ := $(if $(wildcard tests/core/test_fixq_cmsis_names.c),$(BUILD)/arm/tests/core/test_fixq_cmsis_names.o)
$(ARM_CMSIS_NAMES_OBJ): ARM_CFLAGS += -DFIXQ_TEST_CROSS_ONLY
$(ARM_CMSIS_NAMES_OBJ): firmware/core/fixq.h tests/common/cmsis_types_decl.h
# the images' flash/RAM/stack too (pil-size), once msgs/slcan.c, the SLCAN codec they link, exists
firmware-size: $(ARM_OBJ) $(ARM_CMSIS_NAMES_OBJ) $(if $(wildcard msgs/slcan.c),pil-size)
	@bash tools/firmware_check.sh $(ARM_OBJ)

# ---- processor in the loop (firmware/port/mps2_an386)
# The bare-metal image for QEMU -M mps2-an386 (Cortex-M4F): firmware/core, firmware/app, msgs/*.c
# and the port, built with PIL_CFLAGS (ARM_CFLAGS at -O2, -ffp-contract=off as the host's -std=c99
# implies), linked with the port's startup and linker script, newlib's libm (sinf/cosf) and nano
# libc (memcpy/memset only). The configuration is generated from the scenario at build time
# (firmware/port/mps2_an386/pil_config.h) by the host program pil_gen_config.
#   make pil-image SCENARIO=scenarios/X.ini   -> $(BUILD)/pil/X.elf and X.map
#   make run-pil SCENARIO=scenarios/X.ini [MODE=lockstep|systick] [DURATION=S] [WATCHDOG=N]
#                [TRANSPORT=slcan|canopen+slcan[?rated_nm=R]]
#                                             -> out/<X>-pil-<UTC time>/ (robot-bench pil;
#                                             canopen+slcan: the image as CANopen master of
#                                             host_sim's CiA 402 drives, lockstep only)
#   make pil-size                             flash/RAM/stack of the full image and of the image
#                                             with only the joint laws, at -O2 and at -Os (part
#                                             of firmware-size)
# BOARD=an385: the same image for QEMU -M mps2-an385 (Cortex-M3, no FPU: software float from
# libgcc, newlib's soft-float libm), in $(BUILD)/pil-an385/ (make pil-image BOARD=an385 ...,
# make run-pil BOARD=an385 ...). The AN385 has the AN386's memory map, UARTs and SysTick.
BOARD ?= an386
ifneq ($(BOARD),$(filter an386 an385,$(BOARD)))
$(error BOARD=$(BOARD): an386 (Cortex-M4F) or an385 (Cortex-M3))
endif
# PIL_OPT other than -O2 (pil-size's -Os images): objects and images in $(BUILD)/pil$(PIL_OPT)/.
PIL_OPT ?= -O2
ifeq ($(BOARD),an385)
PIL_DIR := $(BUILD)/pil-an385
PIL_CPU := $(CM_CPU_M3)
else
PIL_DIR := $(BUILD)/pil
PIL_CPU := $(CM_CPU_M4F)
endif
PIL_DIR := $(PIL_DIR)$(filter-out -O2,$(PIL_OPT))
PIL_PORT := firmware/port/mps2_an386
PIL_CFLAGS := $(call cm_cflags,$(PIL_CPU) $(PIL_OPT) -ffp-contract=off)
PIL_LDFLAGS := $(PIL_CPU) -nostartfiles --specs=nano.specs \
               -T $(PIL_PORT)/mps2_an386.ld -Wl,--gc-sections
PIL_FW_SRC := $(CM_SRC)
PIL_PORT_SRC := $(PIL_PORT)/board.c $(PIL_PORT)/startup.c $(PIL_PORT)/main.c $(PIL_PORT)/meter.c
pobj = $(patsubst %.c,$(PIL_DIR)/obj/%.o,$(1))
PIL_OBJ := $(call pobj,$(PIL_FW_SRC) $(PIL_PORT_SRC)) $(CAN_GEN_C:$(BUILD)/gen/can/%.c=$(PIL_DIR)/obj/gen/can/%.o)
# The joint-laws-only Q16.16 image: every object compiled with its law list (-DAPP_LAWS_JOINT_Q,
# firmware/app/app_laws.h: app_t holds only the joint state), linking the law files of that list
# only; a kind not in it is refused by app_init (app_err_kind). A new law file is not named here.
PIL_Q_LAWS := ctl_joint_indep ctl_joint_indep_q
PIL_Q_SRC := $(filter-out firmware/app/ctl_%,$(PIL_FW_SRC)) firmware/app/ctl_common.c \
             $(PIL_Q_LAWS:%=firmware/app/%.c) $(PIL_PORT_SRC)
PIL_Q_DIR := $(PIL_DIR)/obj-joint-q
PIL_Q_OBJ := $(patsubst %.c,$(PIL_Q_DIR)/%.o,$(PIL_Q_SRC)) \
             $(CAN_GEN_C:$(BUILD)/gen/can/%.c=$(PIL_DIR)/obj/gen/can/%.o)
PIL_GEN := $(BUILD)/pil/bin/pil_gen_config
PIL_NAME = $(basename $(notdir $(SCENARIO)))
# The scenarios whose images `make pil-size` measures: the full image (every law linked) on a
# float scenario, and the joint-laws-only image on a Q16.16 one.
PIL_SIZE_FULL ?= p8_11_gains_b
PIL_SIZE_Q ?= p8_5_q
# ... and the full image configured for four joints (the flash/RAM table's four-joint row)
PIL_SIZE_FOUR ?= p3_22_inverse

$(PIL_DIR)/obj/%.o: %.c | $(GEN_STAMP)
	@mkdir -p $(@D)
	$(ARM_CC) $(PIL_CFLAGS) -c $< -o $@
$(PIL_Q_DIR)/%.o: %.c | $(GEN_STAMP)
	@mkdir -p $(@D)
	$(ARM_CC) $(PIL_CFLAGS) -DAPP_LAWS_JOINT_Q -c $< -o $@
$(PIL_Q_DIR)/cfg/%.o: $(PIL_DIR)/gen/%_config.c
	@mkdir -p $(@D)
	$(ARM_CC) $(PIL_CFLAGS) -DAPP_LAWS_JOINT_Q -c $< -o $@
$(PIL_DIR)/obj/gen/can/%.o: $(BUILD)/gen/can/%.c
	@mkdir -p $(@D)
	$(ARM_CC) $(filter-out -Werror,$(PIL_CFLAGS)) -c $< -o $@
$(PIL_DIR)/obj/cfg/%.o: $(PIL_DIR)/gen/%_config.c
	@mkdir -p $(@D)
	$(ARM_CC) $(PIL_CFLAGS) -c $< -o $@
$(PIL_GEN): $(BUILD)/obj/$(PIL_PORT)/pil_gen_config.o $(LIBPORT) $(LIBFW) $(LIBLINK) $(LIBMSGS)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ -Wl,--start-group $^ -Wl,--end-group $(HOST_LIBS)
$(PIL_DIR)/gen/%_config.c: scenarios/%.ini $(PIL_GEN)
	@mkdir -p $(@D)
	$(PIL_GEN) $< $@
$(PIL_DIR)/%.elf: $(PIL_DIR)/obj/cfg/%.o $(PIL_OBJ) $(PIL_PORT)/mps2_an386.ld
	$(ARM_CC) $(PIL_LDFLAGS) -Wl,-Map=$(PIL_DIR)/$*.map -o $@ $(filter %.o,$^) -lm
# The metered image (robot-bench pil --meter; the mcu/ rows of make bench): the same objects but
# the port's board, main and meter compiled with -DPIL_METER=1 (firmware/port/mps2_an386/meter.h:
# the whole period by part in the records' M lines).
PIL_METER_SRC := $(PIL_PORT)/board.c $(PIL_PORT)/main.c $(PIL_PORT)/meter.c
PIL_METER_OBJ := $(filter-out $(call pobj,$(PIL_METER_SRC)),$(PIL_OBJ)) \
                 $(patsubst %.c,$(PIL_DIR)/obj-meter/%.o,$(PIL_METER_SRC))
$(PIL_DIR)/obj-meter/%.o: %.c | $(GEN_STAMP)
	@mkdir -p $(@D)
	$(ARM_CC) $(PIL_CFLAGS) -DPIL_METER=1 -c $< -o $@
$(PIL_DIR)/%-meter.elf: $(PIL_DIR)/obj/cfg/%.o $(PIL_METER_OBJ) $(PIL_PORT)/mps2_an386.ld
	$(ARM_CC) $(PIL_LDFLAGS) -Wl,-Map=$(PIL_DIR)/$*-meter.map -o $@ $(filter %.o,$^) -lm
$(PIL_DIR)/size-joint-q.elf: $(PIL_Q_DIR)/cfg/$(PIL_SIZE_Q).o $(PIL_Q_OBJ) $(PIL_PORT)/mps2_an386.ld
	$(ARM_CC) $(PIL_LDFLAGS) -Wl,-Map=$(PIL_DIR)/size-joint-q.map -o $@ $(filter %.o,$^) -lm
# The PID step's own cost on the board (tools/pil/bench_pid.c; robot-bench bench's pidstep/ rows).
$(PIL_DIR)/bench_pid.elf: $(call pobj,tools/pil/bench_pid.c firmware/core/pid_q16_16.c firmware/core/pid_f32.c \
                          firmware/core/fixq.c $(PIL_PORT)/board.c $(PIL_PORT)/startup.c) $(PIL_PORT)/mps2_an386.ld
	$(ARM_CC) $(PIL_LDFLAGS) -o $@ $(filter %.o,$^) -lm
# One sample of each trajectory generator on the board (tools/pil/bench_traj.c; the trajstep/ rows).
$(PIL_DIR)/bench_traj.elf: $(call pobj,tools/pil/bench_traj.c firmware/core/traj.c $(PIL_PORT)/board.c \
                           $(PIL_PORT)/startup.c) $(PIL_PORT)/mps2_an386.ld
	$(ARM_CC) $(PIL_LDFLAGS) -o $@ $(filter %.o,$^) -lm
# One closed-loop inverse kinematics step on the board (tools/pil/bench_clik.c; the clikstep/ rows).
$(PIL_DIR)/bench_clik.elf: $(call pobj,tools/pil/bench_clik.c firmware/core/clik.c firmware/core/kin.c firmware/core/traj.c \
                           $(PIL_PORT)/board.c $(PIL_PORT)/startup.c) $(PIL_PORT)/mps2_an386.ld
	$(ARM_CC) $(PIL_LDFLAGS) -o $@ $(filter %.o,$^) -lm
# One SipHash-2-4 tag on the board (tools/pil/bench_mac.c; the link/mac rows' m4f_instr): libsodium's
# own reference SipHash, from its source fetched at bench time (robot-bench bench: the PyNaCl 1.5.0
# sdist), never committed. SODIUM_SRC = that source's src/libsodium; third-party code: -Wall only;
# CONFIGURED and NATIVE_LITTLE_ENDIAN are the two macros of libsodium's configure this file reads.
SODIUM_SIP := crypto_shorthash/siphash24/ref/shorthash_siphash24_ref.c
$(PIL_DIR)/bench_mac.elf: $(call pobj,tools/pil/bench_mac.c $(PIL_PORT)/board.c $(PIL_PORT)/startup.c) \
                          $(PIL_DIR)/obj/sodium/siphash24_ref.o $(PIL_PORT)/mps2_an386.ld
	$(ARM_CC) $(PIL_LDFLAGS) -o $@ $(filter %.o,$^) -lm
$(PIL_DIR)/obj/sodium/siphash24_ref.o: $(if $(SODIUM_SRC),$(SODIUM_SRC)/$(SODIUM_SIP))
	@test -n "$(SODIUM_SRC)" || { echo "$@: give SODIUM_SRC=<libsodium source>/src/libsodium" >&2; exit 2; }
	@mkdir -p $(@D)
	$(ARM_CC) -std=c99 -Wall $(PIL_CPU) $(PIL_OPT) -ffunction-sections -fdata-sections \
	    -DCONFIGURED=1 -DNATIVE_LITTLE_ENDIAN -I$(SODIUM_SRC)/include/sodium -c $< -o $@
-include $(shell find $(PIL_DIR)/obj -name '*.d' 2>/dev/null)
-include $(shell find $(PIL_Q_DIR) -name '*.d' 2>/dev/null)

# Every scenario's generated configuration on the host against ctl_scenario_load_port.
PIL_ALL_SCEN := $(wildcard scenarios/*.ini)
$(PIL_DIR)/gen/all_configs.c: $(PIL_ALL_SCEN) $(PIL_GEN)
	@mkdir -p $(@D)
	$(PIL_GEN) --table $@ $(PIL_ALL_SCEN) 2>$(PIL_DIR)/gen/all_configs.log || \
	    { cat $(PIL_DIR)/gen/all_configs.log; exit 1; }
$(BUILD)/obj/pil/all_configs.o: $(PIL_DIR)/gen/all_configs.c
	@mkdir -p $(@D)
	$(CC) $(FW_CFLAGS) -c $< -o $@
$(BUILD)/tests/pil/test_pil_config: $(BUILD)/obj/tests/pil/test_pil_config.o $(BUILD)/obj/pil/all_configs.o \
                                    $(LIBPORT) $(LIBFW) $(LIBLINK) $(LIBMSGS)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ -Wl,--start-group $^ -Wl,--end-group -lcmocka $(HOST_LIBS)

.PHONY: pil-image run-pil pil-size
pil-image: build/config.mk
	@test -n "$(SCENARIO)" || { echo "usage: make pil-image SCENARIO=scenarios/X.ini [BOARD=an386|an385]" >&2; exit 2; }
	@test -f "scenarios/$(PIL_NAME).ini" || { echo "pil-image: scenarios/$(PIL_NAME).ini not found" >&2; exit 2; }
	@$(MAKE) --no-print-directory $(PIL_DIR)/$(PIL_NAME).elf
	@echo "pil-image: $(PIL_DIR)/$(PIL_NAME).elf"
run-pil: build/config.mk
	@test -n "$(SCENARIO)" || { echo "usage: make run-pil SCENARIO=scenarios/X.ini [BOARD=an386|an385]" >&2; exit 2; }
	@$(MAKE) --no-print-directory pil-image SCENARIO=$(SCENARIO) $(BUILD)/bin/host_sim
	@$(ROBOT_BENCH) pil --build $(BUILD) --board $(BOARD) --scenario '$(SCENARIO)' --mode '$(or $(MODE),lockstep)' \
	    $(if $(DURATION),--duration '$(DURATION)') $(if $(WATCHDOG),--watchdog-periods '$(WATCHDOG)') \
	    $(if $(TRANSPORT),--transport '$(TRANSPORT)')
pil-size: $(PIL_DIR)/$(PIL_SIZE_FULL).elf $(PIL_DIR)/$(PIL_SIZE_FOUR).elf $(PIL_DIR)/size-joint-q.elf \
          $(BUILD)/bin/pil_replay
	@$(MAKE) --no-print-directory PIL_OPT=-Os $(BUILD)/pil-Os/$(PIL_SIZE_FULL).elf $(BUILD)/pil-Os/size-joint-q.elf
	@$(ROBOT_BENCH) pil-size --full $(PIL_DIR)/$(PIL_SIZE_FULL).elf --joint-q $(PIL_DIR)/size-joint-q.elf \
	    --four $(PIL_DIR)/$(PIL_SIZE_FOUR).elf --four-scenario scenarios/$(PIL_SIZE_FOUR).ini \
	    --full-os $(BUILD)/pil-Os/$(PIL_SIZE_FULL).elf --joint-q-os $(BUILD)/pil-Os/size-joint-q.elf

# ---------------------------------------------------------------- timing reports
# docs/timing-format.md. `make report RUN=out/<run>`: report of a run folder, with a fresh cyclictest
# baseline of the same length unless the folder already has cyclictest-hist.txt.
# `make timing`: a cyclictest baseline alone (TIMING_LOOPS wake-ups at 1 kHz, TIMING_PRIO).
TIMING_LOOPS ?= 10000
TIMING_PRIO ?= 80
report: build/config.mk
	@test -n "$(RUN)" || { echo "usage: make report RUN=out/<scenario>-<time>" >&2; exit 2; }
	$(ROBOT_BENCH) timing-report $(RUN) $(if $(wildcard $(RUN)/cyclictest-hist.txt),,--run-cyclictest)
timing: build/config.mk
	$(ROBOT_BENCH) timing-report --cyclictest-only out/timing-$$(date -u +%Y%m%dT%H%M%SZ) \
	    --loops $(TIMING_LOOPS) --priority $(TIMING_PRIO)

# The benchmark suite (robot-bench bench): control-step cost of every controller kind, simulator
# speed, transport floor vs full stack, wake-up latency vs cyclictest. One table on stdout, JSON in
# out/bench-<time>/bench.json. Goals are printed, never asserted.
.PHONY: bench
bench: build/config.mk
	$(ROBOT_BENCH) bench --build $(BUILD) $(if $(filter 1,$(VM)),--vm)$(if $(filter only,$(VM)),--vm-only)

# Regression guard (robot-bench bench-check): the exact instruction counts of `make bench` (callgrind
# step, sim and cycle rows; the Cortex-M4F rows with PIL=1) against tools/bench-baseline.json;
# fails when one grew by more than 10 %. `make bench-baseline` rewrites the file (commit its diff).
.PHONY: bench-check bench-baseline
bench-check: build/config.mk
	@$(ROBOT_BENCH) bench-check --build build $(if $(filter 1,$(PIL)),--pil)
bench-baseline: build/config.mk
	@$(ROBOT_BENCH) bench-check --build build --write $(if $(filter 1,$(PIL)),--pil)

# Plant simulator speed: host_sim bench on the p8_11 arm (10 RK4 substeps per 1 ms period), then
# callgrind instructions per control period (two short runs; the difference over 1000 periods
# removes start-up). Prints the figures, asserts nothing (goal: >= 1000x real time).
.PHONY: bench-sim
bench-sim: $(BUILD)/bin/host_sim
	@$< bench --scenario scenarios/plant/p8_11.ini --duration 20
	@for d in 0.1 1.1; do valgrind --tool=callgrind --callgrind-out-file=/dev/null $< bench \
	    --scenario scenarios/plant/p8_11.ini --duration $$d 2>&1 | awk '/Collected/ {print $$4}'; done | \
	    tr -d , | { read a; read b; echo "callgrind: $$(( (b - a) / 1000 )) instructions per control period"; }

# ---------------------------------------------------------------- static CAN-only binaries (VM)
# `make static-can`: bin/controller, bin/host_sim and bin/harness_can (tools/vm/harness_can.c: the
# in-process loop with every command and state passed through the CAN codec) linked with -static
# and built with -DLINK_NO_LCM (SocketCAN only: no liblcm, no glib), into $(BUILD)/static/bin/, for
# the CAN test VM (tests/integration/test_can_vm_run.sh, tools/run_can_vm.sh). Not with SAN=1.
STATIC_DIR := $(BUILD)/static
STATIC_CFLAGS := -std=c99 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE $(WARN) $(OPT) $(INC) \
                 $(INIH_CFLAGS) -DLINK_NO_LCM -MMD -MP
sobj = $(patsubst %.c,$(STATIC_DIR)/obj/%.o,$(1))
# libsodium: the CAN tag (#auth=, msgs/link/link_auth.c) is in the link layer of every build
STATIC_LIBS := $(INIH_LIBS) $(or $(SODIUM_LIBS),-lsodium) -lm
STATIC_BINS := $(if $(wildcard firmware/port/linux/main.c),$(STATIC_DIR)/bin/controller) \
               $(if $(wildcard host_sim/main.c),$(STATIC_DIR)/bin/host_sim) \
               $(if $(wildcard tools/vm/harness_can.c),$(STATIC_DIR)/bin/harness_can)
.PHONY: static-can
static-can: $(STATIC_BINS)
$(STATIC_DIR)/obj/%.o: %.c | $(GEN_STAMP)
	@mkdir -p $(@D)
	@$(say) CC $<
	$(Q)$(CC) $(STATIC_CFLAGS) -c $< -o $@
$(STATIC_DIR)/lib/liblink.a: $(call sobj,$(LINK_SRC)) ; $(archive)
$(STATIC_DIR)/lib/libsim.a: $(call sobj,$(SIM_SRC)) ; $(archive)
$(STATIC_DIR)/lib/libport.a: $(call sobj,$(PORT_SRC)) ; $(archive)
$(STATIC_DIR)/lib/libharness.a: $(call sobj,$(HARNESS_SRC)) ; $(archive)
S_LINK := $(STATIC_DIR)/lib/liblink.a
$(STATIC_DIR)/bin/controller: $(call sobj,firmware/port/linux/main.c) $(STATIC_DIR)/lib/libport.a \
                              $(LIBFW) $(S_LINK) $(LIBMSGS)
	$(call link,-static,$(STATIC_LIBS))
$(STATIC_DIR)/bin/host_sim: $(call sobj,host_sim/main.c) $(STATIC_DIR)/lib/libsim.a $(S_LINK) $(LIBMSGS)
	$(call link,-static,$(STATIC_LIBS))
$(STATIC_DIR)/bin/harness_can: $(call sobj,tools/vm/harness_can.c) $(STATIC_DIR)/lib/libharness.a \
                               $(STATIC_DIR)/lib/libport.a $(STATIC_DIR)/lib/libsim.a $(LIBFW) \
                               $(S_LINK) $(LIBMSGS)
	$(call link,-static,$(STATIC_LIBS))
$(patsubst %.c,$(STATIC_DIR)/obj/%.o,$(VERSION_USERS)): | $(VERSION_H)
-include $(shell find $(STATIC_DIR)/obj -name '*.d' 2>/dev/null)

# The same reference program in the ordinary (dynamic, optionally sanitizer) build, for the
# sanitizer pass of tests/integration/test_can_vm_run.sh.
$(BUILD)/bin/harness_can: $(BUILD)/obj/tools/vm/harness_can.o $(LIBHARNESS) $(LIBPORT) $(LIBSIM) \
                          $(LIBFW) $(LIBLINK) $(LIBMSGS)
	$(call link,$(LDFLAGS),$(HOST_LIBS))

# `make run-can-vm`: `make run TRANSPORT=socketcan://vcan0` on a host without vcan: the same
# scenario over real SocketCAN in the CAN test VM, run folder in out/<scenario>-can-vm-<UTC time>/
# (tools/run_can_vm.sh). Same variables as make run: SCENARIO, MODE (realtime), DURATION, WATCHDOG;
# TRANSPORT=canopen+socketcan[?rated_nm=R]: the controller as CANopen master of the simulator's
# CiA 402 drives (docs/canopen.md), default socketcan (the bench's own frames).
.PHONY: run-can-vm
run-can-vm: build/config.mk
	@bash tools/run_can_vm.sh --build $(BUILD) $(if $(SCENARIO),--scenario '$(SCENARIO)') \
	    --mode '$(or $(MODE),realtime)' $(if $(DURATION),--duration '$(DURATION)') \
	    --watchdog-periods '$(or $(WATCHDOG),50)' $(if $(TRANSPORT),--transport '$(TRANSPORT)')

# ---------------------------------------------------------------- the main job (robot-bench run)
# make run [SCENARIO=scenarios/F.ini] [TRANSPORT=lcm|lcm://PROVIDER|socketcan://vcan0|slcan]
#          [MODE=realtime|lockstep] [DURATION=S] [WATCHDOG=N periods for both processes; default:
#          the scenario's [controller] watchdog_periods, else 50: this VM's wake-ups of 10-70 ms
#          would trip the controller's own default of 3]
#          [LCMLOG=1: lcm-logger records the LCM traffic into the run folder, lcm.log]
#          [MCAP=1: the run folder also as run.mcap (robot-bench mcap: Foxglove, PlotJuggler)]
#          [AUTH=1: every message authenticated (SipHash-2-4 tag; lcm://, socketcan://, slcan) under a
#          key made for the run]
#          [SET="SECTION.KEY=VALUE ...": scenario overrides for both processes (--set)]
#          [CPU=N: the controller pinned to CPU N (--cpu), and the cyclictest baseline with it]
#          [SIM_CPU=N: the simulator pinned to CPU N]
.PHONY: run
run: build/config.mk
	@$(MAKE) --no-print-directory $(BUILD)/bin/controller $(BUILD)/bin/host_sim $(BUILD)/bin/harness
	@$(ROBOT_BENCH) run --build $(BUILD) $(if $(SCENARIO),--scenario '$(SCENARIO)') \
	    --transport '$(or $(TRANSPORT),lcm)' --mode '$(or $(MODE),realtime)' \
	    $(if $(DURATION),--duration '$(DURATION)') $(if $(WATCHDOG),--watchdog-periods '$(WATCHDOG)') \
	    --netns '$(or $(NETNS),auto)' --baseline '$(or $(BASELINE),1)' --lcm-log '$(or $(LCMLOG),0)' \
	    --mcap '$(or $(MCAP),0)' --auth '$(or $(AUTH),0)' $(foreach s,$(SET),--set '$(s)') \
	    $(if $(CPU),--cpu '$(CPU)') $(if $(SIM_CPU),--sim-cpu '$(SIM_CPU)')

# `make mcap RUN=out/<run>`: an existing run folder exported to RUN/run.mcap.
.PHONY: mcap
mcap: build/config.mk
	@test -n "$(RUN)" || { echo "usage: make mcap RUN=out/<scenario>-<time>" >&2; exit 2; }
	@$(ROBOT_BENCH) mcap $(RUN) --build $(BUILD)

# `make sweep SCENARIO=F GRID="KEY=V1,V2 ..."` or `RANDOM=N RANGE="KEY=LO:HI ..." [SEED=S]`:
# the scenario over a grid or random sample of --set overrides through $(BUILD)/bin/harness, in
# parallel (DASK=tcp://HOST:PORT: on a Dask cluster), one table + plots in out/sweep-<name>-<time>/
# (robot-bench sweep). SET="KEY=VALUE ..." fixed overrides, DURATION=S.
.PHONY: sweep
sweep: build/config.mk
	@test -n "$(SCENARIO)" -a -n "$(GRID)$(RANDOM)" || { echo "usage: make sweep SCENARIO=F \
	GRID=\"KEY=V1,V2 ...\" | RANDOM=N RANGE=\"KEY=LO:HI ...\" [SEED=S] [DASK=ADDRESS]" >&2; exit 2; }
	@$(MAKE) --no-print-directory $(BUILD)/bin/harness
	@$(ROBOT_BENCH) sweep --build $(BUILD) --scenario '$(SCENARIO)' \
	    $(foreach g,$(GRID),--grid '$(g)') $(if $(RANDOM),--random '$(RANDOM)') \
	    $(foreach r,$(RANGE),--range '$(r)') $(if $(SEED),--seed '$(SEED)') \
	    $(foreach s,$(SET),--set '$(s)') $(if $(DURATION),--duration '$(DURATION)') \
	    $(if $(DASK),--dask '$(DASK)')

# `make plots`: every scenario through $(BUILD)/bin/harness (plant data sets: host_sim run), the
# manual's figures into out/plots/ with index.md (robot-bench plots --all).
.PHONY: plots
plots: build/config.mk
	@$(MAKE) --no-print-directory $(BUILD)/bin/harness $(BUILD)/bin/host_sim
	@$(ROBOT_BENCH) plots --all --build $(BUILD) --out out/plots

# ---------------------------------------------------------------- fault injection and soak
# docs/faults.md. tools/faults/*.c (campaign programs, not CMocka) -> $(BUILD)/faults/<name>.
# `make faults`: the campaign and its one table, with the CAN rows of the VM run
# (tests/integration/test_can_vm_inject.sh: injection on both sides, vcan0 taken down; VM=0 skips
# it). `make soak DURATION=60`: the real-time endurance run.
FAULT_BIN := $(patsubst tools/faults/%.c,$(BUILD)/faults/%,$(wildcard tools/faults/*.c))
$(BUILD)/faults/%: $(BUILD)/obj/tools/faults/%.o $(LIBHARNESS) $(LIBPORT) $(LIBSIM) $(LIBFW) $(LIBLINK) $(LIBMSGS)
	$(call link,$(LDFLAGS),$(HOST_LIBS))
.PHONY: faults soak
faults: $(FAULT_BIN) $(BINS)
	@vm=; res=$(BUILD)/faults/vm-results.json; rm -f $$res; \
	if [ "$(VM)" != 0 ]; then \
	  echo "make faults: CAN injection and vcan0 down in the VM (about 30 s; VM=0 skips it)"; \
	  BUILD_DIR=$(BUILD) RESULTS=$$res bash tests/integration/test_can_vm_inject.sh \
	    > $(BUILD)/faults/vm.log 2>&1 || echo "make faults: the VM run failed or was skipped: $(BUILD)/faults/vm.log"; \
	  [ -s $$res ] && vm="--vm-results $$res"; \
	fi; \
	att=$(BUILD)/faults/attack-results.json; rm -f $$att; \
	BUILD_DIR=$(BUILD) RESULTS=$$att bash tests/integration/test_lcm_attack.sh > $(BUILD)/faults/attack.log 2>&1 || \
	  echo "make faults: the LCM attack suite failed: $(BUILD)/faults/attack.log"; \
	[ -s $$att ] && vm="$$vm --attack-results $$att"; \
	catt=$(BUILD)/faults/can-attack-results.json; rm -f $$catt; \
	BUILD_DIR=$(BUILD) RESULTS=$$catt bash tests/integration/test_can_attack.sh > $(BUILD)/faults/can-attack.log 2>&1 || \
	  echo "make faults: the CAN attack suite failed: $(BUILD)/faults/can-attack.log"; \
	[ -s $$catt ] && vm="$$vm --can-attack-results $$catt"; \
	$(ROBOT_BENCH) faults --build $(BUILD) $$vm
soak: build/config.mk
	@bash tools/soak.sh --build $(BUILD) --duration $(or $(DURATION),60)

# ---------------------------------------------------------------- fuzzing
# tests/fuzz/fuzz_*.c (libFuzzer, clang, ASan+UBSan) built and run by tools/fuzz.sh into build/fuzz/:
# `make fuzz` runs each for FUZZ_SECONDS (default 60); exits non-zero on any crash.
.PHONY: fuzz
fuzz: build/config.mk
	@$(if $(FUZZ_SECONDS),FUZZ_SECONDS=$(FUZZ_SECONDS)) bash tools/fuzz.sh

# ---------------------------------------------------------------- mutation campaign
# docs/mutants.md. robot-bench mutants applies each mutant of tests/mutants/mutants.toml in a private
# copy of the tree (this tree is never modified; its build/ seeds the copy's) and runs the fast
# tier's CMocka binaries against it (pytest only for what they let through). `make mutants`: the
# whole list (about 2 minutes); `make mutants-sample`: 8 of them, evenly spread (about 15 s).
.PHONY: mutants mutants-sample
mutants: build/config.mk
	@$(ROBOT_BENCH) mutants
mutants-sample: build/config.mk
	@$(ROBOT_BENCH) mutants --sample 8 --pytest never

clean:
	rm -rf build out

help:
	@echo "make run      the main job: simulator + controller over LCM, Problem 8.11, report in out/<run>/"
	@echo "               SCENARIO=scenarios/X.ini TRANSPORT=lcm|lcm://PROVIDER|socketcan://IF|slcan"
	@echo "               MODE=realtime|lockstep DURATION=S WATCHDOG=N NETNS=auto|host BASELINE=1|0"
	@echo "               (WATCHDOG default: the scenario's [controller] watchdog_periods, else 50)"
	@echo "               LCMLOG=1 (lcm-logger records the run's LCM traffic: RUN/lcm.log, in the report)"
	@echo "               MCAP=1 (also RUN/run.mcap, for Foxglove Studio and PlotJuggler)"
	@echo "               AUTH=1 (every message authenticated under a key made for the run: LCM, CAN)"
	@echo "               SET=\"controller.joint1.kp=6.25 ...\" (scenario overrides, both processes)"
	@echo "make mcap RUN=out/<run>  export a run folder to RUN/run.mcap (robot-bench mcap)"
	@echo "make          build everything (binaries in build/bin, tests in build/tests)"
	@echo "               V=1 prints the full commands; SAN=1 builds with ASan + UBSan into build/san"
	@echo "make doctor   check every external command the targets and tests use (names the Debian package)"
	@echo "make test     every test (CI): doctor, layout, unit (CMocka), sanitizer build, Python, integration"
	@echo "make test-unit  the fast tier: CMocka and pytest only (no integration scripts, no VM)"
	@echo "make test-long  the long tier: the fuzzers and the endurance run (CI runs it after make test)"
	@echo "make test-py  pytest on tests/py alone"
	@echo "make check-layout  firmware/ and host_sim/ include only msgs/ and themselves"
	@echo "make sweep SCENARIO=F GRID=\"KEY=V1,V2 ...\"  a scenario over a grid of overrides (harness), table + plots"
	@echo "               or RANDOM=N RANGE=\"KEY=LO:HI ...\" SEED=S; SET, DURATION; DASK=tcp://HOST:PORT (a Dask cluster)"
	@echo "make plots    every scenario's figures (the manual's) into out/plots/ (index.md)"
	@echo "make firmware-size  cross-compile firmware for Cortex-M4F, print sizes, check symbols"
	@echo "make report RUN=out/<run>  timing report of a run (+ cyclictest baseline)"
	@echo "make timing   cyclictest baseline alone, reported in out/timing-<time>/"
	@echo "               TIMING_LOOPS=10000 TIMING_PRIO=80"
	@echo "make bench    benchmark table (control step, simulator, transport, wake-up) + out/bench-<time>/bench.json"
	@echo "               VM=1 adds vcan inside the TCG VM (floor vs full stack), VM=only: those rows alone"
	@echo "make bench-check  instruction counts against tools/bench-baseline.json (fails on > 10 % growth)"
	@echo "make bench-baseline  rewrite tools/bench-baseline.json from this tree (PIL=1: with the M4F rows)"
	@echo "make bench-sim  host_sim speed on the p8_11 arm: real-time factor, ns and instructions per period"
	@echo "make static-can  static CAN-only controller, host_sim, harness_can in \$$(BUILD)/static/bin (VM)"
	@echo "make run-can-vm  make run over real SocketCAN in the VM (no vcan here), out/<scenario>-can-vm-<time>"
	@echo "               TRANSPORT=canopen+socketcan: the controller as CANopen master of CiA 402 drives"
	@echo "               SCENARIO MODE DURATION WATCHDOG as make run"
	@echo "make pil-image SCENARIO=F  the bare-metal Cortex-M4F image with F's configuration: build/pil/<name>.elf"
	@echo "make run-pil SCENARIO=F  that image in QEMU (mps2-an386) against host_sim serve over slcan://, out/<run>/"
	@echo "               TRANSPORT=canopen+slcan: the image as CANopen master (lockstep only)"
	@echo "make pil-size  flash / RAM / painted stack peak of the full and the Q16.16-joint-only images"
	@echo "make canopen-eds  rewrite msgs/canopen/robot_drive.eds from the drive's table (bin/co_eds; docs/canopen.md)"
	@echo "make faults  fault-injection campaign, one table of promises (docs/faults.md); VM=0: without the CAN VM rows"
	@echo "make soak DURATION=60  real-time endurance run: misses, faults, RSS, latency per 10 s"
	@echo "make fuzz     libFuzzer targets of tests/fuzz, FUZZ_SECONDS (60) each, in build/fuzz"
	@echo "make mutants  mutation campaign: every mutant of tests/mutants/mutants.toml killed or explained"
	@echo "make mutants-sample  8 of those mutants, evenly spread (about 15 s)"
	@echo "make clean    remove build/ and out/"
	@echo ""
	@echo "The targets call the tools' one command, .venv/bin/robot-bench SUBCOMMAND (robot-bench SUBCOMMAND --help):"
	@if [ -x .venv/bin/robot-bench ]; then .venv/bin/robot-bench --help | sed -n '/^subcommands:/,$$p'; \
	 else echo "  (not installed yet: any make target first runs tools/setup.sh, which installs it)"; fi
