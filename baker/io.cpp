// Aligned file reads and crash-safe (temporary + fsync + rename) writes.
#include "pneuma/baker/io.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace pneuma::baker {

void AlignedBytes::Free::operator()(uint8_t* p) const { std::free(p); }

AlignedBytes::AlignedBytes(size_t size) : size_(size) {
    const size_t rounded = (size + 15) / 16 * 16;
    data_.reset((uint8_t*)std::aligned_alloc(16, rounded ? rounded : 16));
    if (!data_) throw std::bad_alloc();
}

AlignedBytes::AlignedBytes(const void* data, size_t size) : AlignedBytes(size) {
    if (size) std::memcpy(data_.get(), data, size);
}

Status read_file(const std::string& path, AlignedBytes& out, uint64_t max_size) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return Status::error(path + ": cannot open: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        return Status::error(path + ": not a regular file");
    }
    if ((uint64_t)st.st_size > max_size) {
        ::close(fd);
        return Status::error(path + ": file is " + std::to_string(st.st_size) + " bytes, above the limit of " +
                             std::to_string(max_size));
    }
    AlignedBytes bytes((size_t)st.st_size);
    size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            ::close(fd);
            return Status::error(path + ": read failed: " + (n < 0 ? std::strerror(errno) : "unexpected end of file"));
        }
        done += (size_t)n;
    }
    ::close(fd);
    out = std::move(bytes);
    return {};
}

Status write_file_atomic(const std::string& path, std::span<const uint8_t> bytes) {
    const size_t slash = path.find_last_of('/');
    const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
    std::string tmp = path + ".tmp-XXXXXX";
    std::vector<char> name(tmp.begin(), tmp.end());
    name.push_back('\0');
    const int fd = ::mkstemp(name.data());
    if (fd < 0) return Status::error(path + ": cannot create a temporary file in " + dir + ": " + std::strerror(errno));
    tmp.assign(name.data());
    size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            const std::string why = std::strerror(errno);
            ::close(fd);
            ::unlink(tmp.c_str());
            return Status::error(path + ": write failed: " + why);
        }
        done += (size_t)n;
    }
    ::fchmod(fd, 0644);
    if (::fsync(fd) != 0 || ::close(fd) != 0) {
        ::unlink(tmp.c_str());
        return Status::error(path + ": flushing to disk failed: " + std::strerror(errno));
    }
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        ::unlink(tmp.c_str());
        return Status::error(path + ": cannot replace the file: " + why);
    }
    // Make the rename itself durable.
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        ::fsync(dfd);
        ::close(dfd);
    }
    return {};
}

}  // namespace pneuma::baker
