# Makefile -- bvq_robot for the STM32F103 Blue Pill.
# Needs arm-none-eabi-gcc (Debian: gcc-arm-none-eabi
# libnewlib-arm-none-eabi). `make`, then `make flash`.
# `make emu` builds bvq_robot-qemu.elf for QEMU's
# stm32vldiscovery (-DBVQ_EMULATOR; never flash it);
# `make qemu` runs it with USART1 on a pty.
CC = arm-none-eabi-gcc
OBJCOPY = arm-none-eabi-objcopy
SIZE = arm-none-eabi-size
CFLAGS = -mcpu=cortex-m3 -mthumb -Os -g \
  -std=c99 -Wall -Wextra -Werror \
  -ffunction-sections -fdata-sections
LDFLAGS = -T stm32f103c8.ld -nostartfiles \
  --specs=nano.specs --specs=nosys.specs \
  -Wl,--gc-sections
SRC = src/startup.c src/main.c src/bvq_policy.c \
  src/bvq_hooks.c src/bvq_link.c \
  src/bvq_port_usart1.c
all: bvq_robot.bin bvq_robot.hex
	$(SIZE) bvq_robot.elf

bvq_robot.elf: $(SRC) src/*.h stm32f103c8.ld
	$(CC) $(CFLAGS) $(LDFLAGS) -Wl,-Map=bvq_robot.map \
	  -o $@ $(SRC)

bvq_robot.bin: bvq_robot.elf
	$(OBJCOPY) -O binary $< $@

bvq_robot.hex: bvq_robot.elf
	$(OBJCOPY) -O ihex $< $@

emu: bvq_robot-qemu.elf

bvq_robot-qemu.elf: $(SRC) src/*.h stm32f103c8.ld
	$(CC) $(CFLAGS) -DBVQ_EMULATOR $(LDFLAGS) \
	  -Wl,--defsym=BVQ_RAM_SIZE=8192 -o $@ $(SRC)

qemu: bvq_robot-qemu.elf
	qemu-system-arm -M stm32vldiscovery -nographic \
	  -monitor none -serial pty -kernel $<

# ST-Link: st-flash; USB-serial bootloader (BOOT0=1):
# make uart PORT=/dev/ttyUSB0
flash: bvq_robot.bin
	st-flash --reset write $< 0x08000000

uart: bvq_robot.bin
	stm32flash -w $< -v -g 0x0 $(PORT)

clean:
	rm -f bvq_robot.elf bvq_robot.bin bvq_robot.hex \
	  bvq_robot.map bvq_robot-qemu.elf

.PHONY: all emu qemu flash uart clean
