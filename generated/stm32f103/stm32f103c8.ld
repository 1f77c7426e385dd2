/* stm32f103c8.ld -- Blue Pill: 64 KB flash,
 * 20 KB SRAM. const tables stay in flash. */
ENTRY(Reset_Handler)
MEMORY
{
  FLASH (rx) : ORIGIN = 0x08000000, LENGTH = 64K
  RAM (rwx) : ORIGIN = 0x20000000, LENGTH = 20K
}
SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : {
    *(.text*)
    *(.rodata*)
    . = ALIGN(4);
  } > FLASH
  _sidata = LOADADDR(.data);
  .data : {
    _sdata = .;
    *(.data*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH
  .bss : {
    _sbss = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > RAM
  /* `make emu` passes BVQ_RAM_SIZE=8K: QEMU's
   * stm32vldiscovery (STM32F100) has 8 KB SRAM */
  _estack = ORIGIN(RAM) + (DEFINED(BVQ_RAM_SIZE)
                           ? BVQ_RAM_SIZE : LENGTH(RAM));
  ASSERT(_ebss + 1K <= _estack, "less than 1 KB left for the stack")
}
