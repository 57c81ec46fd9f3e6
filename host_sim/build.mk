# host_sim/: the plant simulator (included by the top-level Makefile).
#   host_sim/*.c (but main.c) -> libsim.a;  host_sim/main.c -> bin/host_sim
# It links msgs/ only: a call into firmware/ fails this link.
SIM_SRC := $(filter-out host_sim/main.c,$(wildcard host_sim/*.c))
SIM_OBJ := $(call obj,$(SIM_SRC))
$(LIBSIM): $(SIM_OBJ) ; $(archive)
BINS += $(if $(wildcard host_sim/main.c),$(BUILD)/bin/host_sim)
$(BUILD)/bin/host_sim: $(BUILD)/obj/host_sim/main.o $(LIBSIM) $(LIBLINK) $(LIBMSGS)
	$(call link,$(LDFLAGS),$(HOST_LIBS))
