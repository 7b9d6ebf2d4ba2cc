/* STM32F405RG (QEMU netduinoplus2) / STM32F415: 1 MB flash, 128 kB SRAM (the 64 kB CCM is unused). */
ENTRY(reset_handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 896K
  /* Sector 11: the vehicle's provisioning record (firmware/provisioning.hpp), written apart from
     the image by its programmer (swarm-agent provision). */
  PROVISIONING (r) : ORIGIN = 0x080E0000, LENGTH = 128K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
_provisioning = ORIGIN(PROVISIONING);

/* The stack grows down from the top of SRAM; the startup code paints it to measure its depth. */
_estack = ORIGIN(RAM) + LENGTH(RAM);
_stack_size = 12K;  /* the control step in flight uses 6.7 kB (core self-test) */

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) KEEP(*(.isr_vector.irq)) } > FLASH
  .text : { *(.text*) *(.rodata*) . = ALIGN(4); } > FLASH
  .ARM.exidx : { *(.ARM.exidx*) } > FLASH
  .init_array : {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH
  _sidata = LOADADDR(.data);
  .data : { _sdata = .; *(.data*) . = ALIGN(4); _edata = .; } > RAM AT > FLASH
  .bss (NOLOAD) : { _sbss = .; *(.bss*) *(COMMON) . = ALIGN(4); _ebss = .; } > RAM
  /* Kept across a reset (the crash record, the boot count): neither loaded nor cleared. */
  .noinit (NOLOAD) : { *(.noinit*) . = ALIGN(4); _enoinit = .; } > RAM
  _stack_bottom = _estack - _stack_size;
  ASSERT(_enoinit <= _stack_bottom, "static RAM overlaps the stack")
  /DISCARD/ : { *(.ARM.attributes) }
}
