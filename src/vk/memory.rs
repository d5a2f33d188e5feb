//! Buffers and their memory (gpu-allocator), and the parts of them a dispatch binds.

use std::mem::ManuallyDrop;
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
    pub(super) alloc: ManuallyDrop<Allocation>,
    pub(super) size: u64,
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
            .mapped_slice_mut()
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
            .mapped_slice_mut()
            .ok_or_else(|| Error::invalid("buffer memory is not host-visible"))?
            .fill(byte);
        Ok(())
    }
    /// The buffer's bytes, readable after the dispatch that wrote them finished.
    pub fn read(&self) -> Result<&[u8]> {
        let s = self
            .alloc
            .mapped_slice()
            .ok_or_else(|| Error::invalid("buffer memory is not host-visible"))?;
        Ok(&s[..self.size as usize])
    }
    /// The buffer's bytes, writable by the host between dispatches.
    pub fn read_mut(&mut self) -> Result<&mut [u8]> {
        let size = self.size as usize;
        let s = self
            .alloc
            .mapped_slice_mut()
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
        // SAFETY: the buffer is idle (every dispatch waits on its fence before returning), and the
        // allocation is taken exactly once here.
        unsafe {
            let alloc = ManuallyDrop::take(&mut self.alloc);
            if let Ok(mut a) = self.shared.allocator.lock() {
                let _ = a.free(alloc);
            }
            self.shared.device.destroy_buffer(self.buffer, None);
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
            alloc: ManuallyDrop::new(alloc),
            size,
        })
    }

    /// Whether `b` was created on this device (a buffer of another device must never be bound).
    pub fn owns(&self, b: &Buffer) -> bool {
        Arc::ptr_eq(&self.shared, &b.shared)
    }
}
