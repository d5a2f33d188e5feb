//! Buffers and their memory (gpu-allocator), and the parts of them a dispatch binds.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};

use super::device::{Gpu, Shared};
use super::fault::Fault;
use super::vkerr;
use crate::error::{Error, Result};

/// Where a buffer lives: written by the host or read back by it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BufferUse {
    /// Host writes, shader reads.
    Upload,
    /// Shader writes, host reads.
    Readback,
}

/// A storage buffer with its memory. Host-visible so it can be written and read in place.
pub struct Buffer {
    pub(super) shared: Arc<Shared>,
    pub(super) buffer: vk::Buffer,
    pub(super) alloc: Option<Allocation>,
    /// Host memory the buffer reads where it lies ([`Gpu::import_host`]), in place of `alloc`.
    imported: Option<vk::DeviceMemory>,
    pub(super) size: u64,
}

/// Host memory a device reads where it lies ([`Gpu::import_host`]): a read-only storage buffer
/// over the caller's slice, which it borrows, so it cannot outlive it.
pub struct HostImport<'a> {
    buf: Buffer,
    /// Where the slice starts in the buffer (the buffer starts at the aligned address below it).
    offset: u64,
    len: u64,
    _slice: std::marker::PhantomData<&'a [u8]>,
}

impl HostImport<'_> {
    /// Bytes [at, at + range) of the slice as a binding.
    pub fn bind(&self, at: u64, range: u64) -> Result<Bind<'_>> {
        if at + range > self.len {
            return Err(Error::invalid(format!(
                "bytes [{at}, {}) of an imported slice of {}",
                at + range,
                self.len
            )));
        }
        Ok(Bind {
            buffer: &self.buf,
            offset: self.offset + at,
            range,
        })
    }
}

impl Buffer {
    /// Size in bytes.
    pub fn size(&self) -> u64 {
        self.size
    }
    /// Copies `data` to the start of the buffer.
    pub fn write(&mut self, data: &[u8]) -> Result<()> {
        let dst = self
            .alloc
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| Error::invalid("buffer memory is not host-visible"))?;
        if data.len() > dst.len() {
            return Err(Error::invalid("upload larger than its buffer"));
        }
        dst[..data.len()].copy_from_slice(data);
        Ok(())
    }
    /// Sets every byte of the buffer to `byte`.
    pub fn fill(&mut self, byte: u8) -> Result<()> {
        self.alloc
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| Error::invalid("buffer memory is not host-visible"))?
            .fill(byte);
        Ok(())
    }
    /// The buffer's bytes, readable after the dispatch that wrote them finished.
    pub fn read(&self) -> Result<&[u8]> {
        let s = self
            .alloc
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .ok_or_else(|| Error::invalid("buffer memory is not host-visible"))?;
        Ok(&s[..self.size as usize])
    }
    /// The buffer's bytes, writable by the host between dispatches.
    pub fn read_mut(&mut self) -> Result<&mut [u8]> {
        let size = self.size as usize;
        let s = self
            .alloc
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| Error::invalid("buffer memory is not host-visible"))?;
        Ok(&mut s[..size])
    }
}

/// A binding of `range` bytes of a buffer from `offset`: a part of a buffer larger than the
/// device's binding range can be bound, one part per dispatch.
#[derive(Clone, Copy)]
pub struct Bind<'a> {
    /// The buffer.
    pub buffer: &'a Buffer,
    /// First byte (a multiple of the device's offset alignment for storage bindings).
    pub offset: u64,
    /// Bytes bound.
    pub range: u64,
}

impl<'a> From<&'a Buffer> for Bind<'a> {
    /// The whole buffer.
    fn from(buffer: &'a Buffer) -> Bind<'a> {
        Bind {
            buffer,
            offset: 0,
            range: buffer.size,
        }
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        if self.shared.is_abandoned() {
            return;
        }
        // SAFETY: the buffer is idle (every dispatch waits on its fence before returning), it is
        // destroyed before its memory is freed, and each is released exactly once here.
        unsafe {
            self.shared.device.destroy_buffer(self.buffer, None);
            if let Some(m) = self.imported.take() {
                self.shared.device.free_memory(m, None);
            }
        }
        if let (Some(alloc), Ok(mut a)) = (self.alloc.take(), self.shared.allocator.lock()) {
            let _ = a.free(alloc);
        }
    }
}

impl Gpu {
    /// A storage buffer holding `data` (host-written, shader-read).
    pub fn upload(&self, data: &[u8], what: &'static str) -> Result<Buffer> {
        let mut b = self.buffer(data.len() as u64, BufferUse::Upload, what)?;
        b.write(data)?;
        Ok(b)
    }

    /// A host-visible storage buffer of `size` bytes (at least 16).
    pub fn buffer(&self, size: u64, usage: BufferUse, what: &'static str) -> Result<Buffer> {
        let size = size.max(16);
        let d = &self.shared.device;
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_BUFFER)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info.
        let buffer = unsafe { d.create_buffer(&info, None) }.map_err(vkerr("vkCreateBuffer"))?;
        // SAFETY: the buffer was just created on this device.
        let requirements = unsafe { d.get_buffer_memory_requirements(buffer) };
        let location = match usage {
            BufferUse::Upload => MemoryLocation::CpuToGpu,
            BufferUse::Readback => MemoryLocation::GpuToCpu,
        };
        let alloc = if self.faults.hit(Fault::Alloc) {
            Err(gpu_allocator::AllocationError::OutOfMemory)
        } else {
            self.shared
                .allocator
                .lock()
                .map_err(|_| Error::invalid("allocator lock poisoned"))?
                .allocate(&AllocationCreateDesc {
                    name: what,
                    requirements,
                    location,
                    linear: true,
                    allocation_scheme: AllocationScheme::GpuAllocatorManaged,
                })
        };
        let alloc = match alloc {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: the buffer has no memory bound and is unused.
                unsafe { d.destroy_buffer(buffer, None) };
                return Err(Error::Alloc {
                    what,
                    bytes: size,
                    msg: e.to_string(),
                });
            }
        };
        // SAFETY: the allocation satisfies the buffer's requirements and is bound once.
        if let Err(r) = unsafe { d.bind_buffer_memory(buffer, alloc.memory(), alloc.offset()) } {
            if let Ok(mut a) = self.shared.allocator.lock() {
                let _ = a.free(alloc);
            }
            // SAFETY: unused buffer.
            unsafe { d.destroy_buffer(buffer, None) };
            return Err(Error::Vk {
                call: "vkBindBufferMemory",
                result: r,
            });
        }
        Ok(Buffer {
            shared: self.shared.clone(),
            buffer,
            alloc: Some(alloc),
            imported: None,
            size,
        })
    }

    /// `bytes` as a read-only storage buffer the device reads where they lie
    /// (VK_EXT_external_memory_host), or `None` where that cannot be done: no extension, an
    /// import alignment above the page size (the aligned range would reach pages that hold none
    /// of the slice and may not be mapped), or a driver that refuses this memory. The import
    /// covers the aligned range around the slice; bindings stay within the slice.
    pub fn import_host<'a>(&self, bytes: &'a [u8]) -> Option<HostImport<'a>> {
        const PAGE: u64 = 4096;
        let align = self.info.host_import_alignment?;
        let ext = self.shared.host_memory.as_ref()?;
        if bytes.is_empty() || align > PAGE || !align.is_power_of_two() {
            return None;
        }
        let start = bytes.as_ptr() as u64;
        let base = start & !(align - 1);
        let size = (start + bytes.len() as u64).next_multiple_of(align) - base;
        let handle = vk::ExternalMemoryHandleTypeFlags::HOST_ALLOCATION_EXT;
        let d = &self.shared.device;
        let host = base as *mut std::ffi::c_void;
        let mut props = vk::MemoryHostPointerPropertiesEXT::default();
        // SAFETY: `host` is aligned to the device's import alignment, and the pages from it to
        // the end of the aligned range each hold bytes of `bytes`, so they are mapped.
        let r = unsafe {
            (ext.fp().get_memory_host_pointer_properties_ext)(
                ext.device(),
                handle,
                host,
                &mut props,
            )
        };
        if r != vk::Result::SUCCESS {
            return None;
        }
        let mut external = vk::ExternalMemoryBufferCreateInfo::default().handle_types(handle);
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(vk::BufferUsageFlags::STORAGE_BUFFER)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .push_next(&mut external);
        // SAFETY: valid device and create info; the chained struct outlives the call.
        let buffer = unsafe { d.create_buffer(&info, None) }.ok()?;
        // SAFETY: the buffer was just created on this device.
        let req = unsafe { d.get_buffer_memory_requirements(buffer) };
        let types = req.memory_type_bits & props.memory_type_bits;
        if types == 0 || req.size > size || !base.is_multiple_of(req.alignment.max(1)) {
            // SAFETY: the buffer has no memory bound and is unused.
            unsafe { d.destroy_buffer(buffer, None) };
            return None;
        }
        let mut import = vk::ImportMemoryHostPointerInfoEXT::default()
            .handle_type(handle)
            .host_pointer(host);
        let ainfo = vk::MemoryAllocateInfo::default()
            .allocation_size(size)
            .memory_type_index(types.trailing_zeros())
            .push_next(&mut import);
        // SAFETY: `host` and `size` are multiples of the import alignment, the range is mapped
        // (above) and outlives the import: the returned HostImport borrows `bytes` and frees the
        // memory when dropped. The device only reads it (the kernels declare it readonly).
        let memory = match unsafe { d.allocate_memory(&ainfo, None) } {
            Ok(m) => m,
            Err(_) => {
                // SAFETY: unused buffer without memory.
                unsafe { d.destroy_buffer(buffer, None) };
                return None;
            }
        };
        // SAFETY: the memory satisfies the buffer's requirements (checked above) and is bound once.
        if unsafe { d.bind_buffer_memory(buffer, memory, 0) }.is_err() {
            // SAFETY: both are unused; the buffer is destroyed before its memory is freed.
            unsafe {
                d.destroy_buffer(buffer, None);
                d.free_memory(memory, None);
            }
            return None;
        }
        Some(HostImport {
            buf: Buffer {
                shared: self.shared.clone(),
                buffer,
                alloc: None,
                imported: Some(memory),
                size,
            },
            offset: start - base,
            len: bytes.len() as u64,
            _slice: std::marker::PhantomData,
        })
    }

    /// Whether `b` was created on this device (a buffer of another device must never be bound).
    pub fn owns(&self, b: &Buffer) -> bool {
        Arc::ptr_eq(&self.shared, &b.shared)
    }
}
