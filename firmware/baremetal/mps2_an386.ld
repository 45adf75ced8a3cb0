/* Memory map of the example image: the Arm MPS2 AN386 FPGA image (Cortex-M4F), as emulated by
 * `qemu-system-arm -M mps2-an386`: code in ZBT SSRAM1 at 0x00000000, data in ZBT SSRAM2/3 at 0x20000000.
 * Lengths are cut to a small Cortex-M4F MCU (512 KiB flash, 128 KiB SRAM), so the link fails if the
 * example outgrows one. On a real part change ORIGIN/LENGTH only; the section layout is generic. */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 512K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

_stack_bytes = 12K;

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  _sidata = LOADADDR(.data);
  .data :
  {
    . = ALIGN(8);
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(8);
    _edata = .;
  } > RAM AT > FLASH

  .bss (NOLOAD) :
  {
    . = ALIGN(16);
    _sbss = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(16);
    _ebss = .;
  } > RAM

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    . = . + _stack_bytes;
    _estack = .;
  } > RAM

  /* Heap start for newlib's _sbrk: only the negative-control image (alloc_probe) ever uses it. */
  PROVIDE(end = .);
  PROVIDE(_end = .);

  /DISCARD/ : { *(.ARM.attributes.discarded) }
}
