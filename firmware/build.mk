# firmware/: the controller (included by the top-level Makefile).
#   firmware/core/*.c firmware/app/*.c      -> libfw.a   (C99, no OS: FW_CFLAGS; cross-compiled)
#   firmware/port/linux/*.c (but main.c)    -> libport.a (the OS side of the controller: POSIX)
#   firmware/port/linux/main.c              -> bin/controller
# The bare-metal port (firmware/port/mps2_an386) is built by the Makefile's PIL section.
FW_SRC   := $(wildcard firmware/core/*.c firmware/app/*.c)
PORT_SRC := $(filter-out firmware/port/linux/main.c,$(wildcard firmware/port/linux/*.c))
FW_OBJ   := $(call obj,$(FW_SRC))
PORT_OBJ := $(call obj,$(PORT_SRC))
$(BUILD)/obj/firmware/%.o: firmware/%.c | $(GEN_STAMP)
	$(call compile,$(if $(findstring /port/,$<),$(HOST_CFLAGS),$(FW_CFLAGS)))
$(LIBFW): $(FW_OBJ) ; $(archive)
$(LIBPORT): $(PORT_OBJ) ; $(archive)
BINS += $(if $(wildcard firmware/port/linux/main.c),$(BUILD)/bin/controller)
$(BUILD)/bin/controller: $(BUILD)/obj/firmware/port/linux/main.o $(LIBPORT) $(LIBFW) $(LIBLINK) $(LIBMSGS)
	$(call link,$(LDFLAGS),$(HOST_LIBS))
