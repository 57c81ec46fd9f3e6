# firmware/: the controller (included by the top-level Makefile).
#   firmware/core/*.c firmware/app/*.c      -> libfw.a   (C99, no OS: FW_CFLAGS; cross-compiled)
#   firmware/port/linux/*.c (but main.c)    -> libport.a (the OS side of the controller: POSIX),
#   firmware/port/host/*.c                     with the host-side code every port uses: the scenario
#                                              reader (the Linux controller at start, the bare-metal
#                                              port's configuration generator at build time)
#   firmware/port/linux/main.c              -> bin/controller
# The bare-metal port (firmware/port/mps2_an386) is built by the Makefile's PIL section.
FW_SRC   := $(wildcard firmware/core/*.c firmware/app/*.c)
PORT_SRC := $(filter-out firmware/port/linux/main.c,$(wildcard firmware/port/linux/*.c)) \
            $(wildcard firmware/port/host/*.c)
FW_OBJ   := $(call obj,$(FW_SRC))
PORT_OBJ := $(call obj,$(PORT_SRC))
$(BUILD)/obj/firmware/%.o: firmware/%.c | $(GEN_STAMP)
	$(call compile,$(if $(findstring /port/,$<),$(HOST_CFLAGS),$(FW_CFLAGS)))
$(LIBFW): $(FW_OBJ) ; $(archive)
$(LIBPORT): $(PORT_OBJ) ; $(archive)
BINS += $(if $(wildcard firmware/port/linux/main.c),$(BUILD)/bin/controller)
$(BUILD)/bin/controller: $(BUILD)/obj/firmware/port/linux/main.o $(LIBPORT) $(LIBFW) $(LIBLINK) $(LIBMSGS)
	$(call link,$(LDFLAGS),$(HOST_LIBS))

# The joint-laws-only Q16.16 law list on the host (firmware/app/app_laws.h, -DAPP_LAWS_JOINT_Q):
# firmware/ compiled with it, without the other families' files, for tests/app/test_laws_joint_q
# (compiled with the same define: app_t's layout depends on it).
FWQ_SRC := $(filter-out firmware/app/ctl_%,$(FW_SRC)) firmware/app/ctl_common.c \
           firmware/app/ctl_joint_indep.c firmware/app/ctl_joint_indep_q.c
FWQ_OBJ := $(patsubst %.c,$(BUILD)/obj-joint-q/%.o,$(FWQ_SRC))
LIBFWQ := $(BUILD)/lib/libfw-joint-q.a
$(BUILD)/obj-joint-q/firmware/%.o: firmware/%.c | $(GEN_STAMP)
	@mkdir -p $(@D)
	@$(say) CC $< [joint-q]
	$(Q)$(CC) $(FW_CFLAGS) -DAPP_LAWS_JOINT_Q -c $< -o $@
$(LIBFWQ): $(FWQ_OBJ) ; $(archive)
-include $(shell find $(BUILD)/obj-joint-q/firmware -name '*.d' 2>/dev/null)
