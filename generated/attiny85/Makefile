# Makefile -- bvq_robot for the ATtiny85, bare avr-gcc
# and avr-libc (Debian: gcc-avr avr-libc; avrdude to
# flash). `make`, then `make fuses` once per chip and
# `make flash` (a USBasp: PROGRAMMER=usbasp; an
# Arduino as ISP: PROGRAMMER=arduino PORT=/dev/ttyACM0).
CC = avr-gcc
OBJCOPY = avr-objcopy
SIZE = avr-size
MCU = attiny85
PART = t85
PROGRAMMER = usbasp
PORT = usb
F_CPU = 16000000UL
CFLAGS = -mmcu=$(MCU) -DF_CPU=$(F_CPU) -Os -g \
  -std=c99 -Wall -Wextra -Werror \
  -ffunction-sections -fdata-sections
LDFLAGS = -Wl,--gc-sections
SRC = src/main.c src/bvq_policy.c src/bvq_hooks.c \
  src/bvq_link.c

all: bvq_robot.hex
	$(SIZE) bvq_robot.elf

bvq_robot.elf: $(SRC) src/*.h
	$(CC) $(CFLAGS) $(LDFLAGS) -Wl,-Map=bvq_robot.map \
	  -o $@ $(SRC)

bvq_robot.hex: bvq_robot.elf
	$(OBJCOPY) -O ihex -R .eeprom $< $@

# 16 MHz from the PLL, brown-out at 4.3 V, RESET kept
fuses:
	avrdude -c $(PROGRAMMER) -P $(PORT) -p $(PART) \
	  -U lfuse:w:0xE1:m \
	  -U hfuse:w:0xDC:m \
	  -U efuse:w:0xFF:m

flash: bvq_robot.hex
	avrdude -c $(PROGRAMMER) -P $(PORT) -p $(PART) \
	  -U flash:w:$<:i

clean:
	rm -f bvq_robot.elf bvq_robot.hex bvq_robot.map

.PHONY: all fuses flash clean
