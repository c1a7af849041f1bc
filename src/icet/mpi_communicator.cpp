// IceTMPI.h: icetCreateMPICommunicator and icetDestroyMPICommunicator, IceT's communicator object
// over an MPI communicator (its own duplicate). Every member function forwards to MPI; a bad
// argument (an unknown IceT type, a null request) raises an IceT error instead of reaching MPI.
#include <IceTMPI.h>

#include "icet/icet_dev.hpp"

namespace {

constexpr IceTEnum kRequestMagic = 0xD7168u;

MPI_Comm& mpi(IceTCommunicator self) { return *static_cast<MPI_Comm*>(self->data); }

void fail(const char* function, const char* message) {
  icetRaiseDiagnostic(ICET_INVALID_VALUE, ICET_DIAG_ERRORS, __FILE__, __LINE__, "sortlast: %s: %s", function, message);
}

// The MPI type of an IceT type, or MPI_DATATYPE_NULL (after an error) for one that has none.
MPI_Datatype type_of(IceTEnum type, const char* function) {
  switch (type) {
    case ICET_BOOLEAN: return MPI_BYTE;
    case ICET_BYTE: return MPI_BYTE;
    case ICET_SHORT: return MPI_SHORT;
    case ICET_INT: return MPI_INT;
    case ICET_FLOAT: return MPI_FLOAT;
    case ICET_DOUBLE: return MPI_DOUBLE;
    default: fail(function, "an IceT type with no MPI type"); return MPI_DATATYPE_NULL;
  }
}

IceTCommunicator make(MPI_Comm duplicate);

IceTCommunicator duplicate(IceTCommunicator self) {
  MPI_Comm dup = MPI_COMM_NULL;
  MPI_Comm_dup(mpi(self), &dup);
  return make(dup);
}

void destroy(IceTCommunicator self) {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Comm_free(&mpi(self));
  delete static_cast<MPI_Comm*>(self->data);
  delete self;
}

IceTCommunicator subset(IceTCommunicator self, int count, const IceTInt32* ranks) {
  MPI_Group all = MPI_GROUP_NULL, some = MPI_GROUP_NULL;
  MPI_Comm_group(mpi(self), &all);
  MPI_Group_incl(all, count, ranks, &some);
  MPI_Comm made = MPI_COMM_NULL;
  MPI_Comm_create(mpi(self), some, &made);  // collective over self; MPI_COMM_NULL outside the group
  MPI_Group_free(&some);
  MPI_Group_free(&all);
  return made == MPI_COMM_NULL ? ICET_COMM_NULL : make(made);
}

void barrier(IceTCommunicator self) { MPI_Barrier(mpi(self)); }

void send(IceTCommunicator self, const void* buf, int count, IceTEnum type, int dest, int tag) {
  if (MPI_Datatype t = type_of(type, "Send"); t != MPI_DATATYPE_NULL) MPI_Send(buf, count, t, dest, tag, mpi(self));
}

void recv(IceTCommunicator self, void* buf, int count, IceTEnum type, int src, int tag) {
  if (MPI_Datatype t = type_of(type, "Recv"); t != MPI_DATATYPE_NULL)
    MPI_Recv(buf, count, t, src, tag, mpi(self), MPI_STATUS_IGNORE);
}

void sendrecv(IceTCommunicator self, const void* sendbuf, int sendcount, IceTEnum sendtype, int dest, int sendtag,
              void* recvbuf, int recvcount, IceTEnum recvtype, int src, int recvtag) {
  MPI_Datatype st = type_of(sendtype, "Sendrecv"), rt = type_of(recvtype, "Sendrecv");
  if (st != MPI_DATATYPE_NULL && rt != MPI_DATATYPE_NULL)
    MPI_Sendrecv(sendbuf, sendcount, st, dest, sendtag, recvbuf, recvcount, rt, src, recvtag, mpi(self),
                 MPI_STATUS_IGNORE);
}

void gather(IceTCommunicator self, const void* sendbuf, int sendcount, IceTEnum type, void* recvbuf, int root) {
  if (MPI_Datatype t = type_of(type, "Gather"); t != MPI_DATATYPE_NULL)
    MPI_Gather(sendbuf, sendcount, t, recvbuf, sendcount, t, root, mpi(self));
}

void gatherv(IceTCommunicator self, const void* sendbuf, int sendcount, IceTEnum type, void* recvbuf,
             const int* recvcounts, const int* recvoffsets, int root) {
  if (MPI_Datatype t = type_of(type, "Gatherv"); t != MPI_DATATYPE_NULL)
    MPI_Gatherv(sendbuf, sendcount, t, recvbuf, recvcounts, recvoffsets, t, root, mpi(self));
}

void allgather(IceTCommunicator self, const void* sendbuf, int sendcount, IceTEnum type, void* recvbuf) {
  if (MPI_Datatype t = type_of(type, "Allgather"); t != MPI_DATATYPE_NULL)
    MPI_Allgather(sendbuf, sendcount, t, recvbuf, sendcount, t, mpi(self));
}

void alltoall(IceTCommunicator self, const void* sendbuf, int sendcount, IceTEnum type, void* recvbuf) {
  if (MPI_Datatype t = type_of(type, "Alltoall"); t != MPI_DATATYPE_NULL)
    MPI_Alltoall(sendbuf, sendcount, t, recvbuf, sendcount, t, mpi(self));
}

IceTCommRequest request_of(MPI_Request r) {
  auto* request = new IceTCommRequestStruct;
  request->magic_number = kRequestMagic;
  request->internals = new MPI_Request(r);
  return request;
}

IceTCommRequest isend(IceTCommunicator self, const void* buf, int count, IceTEnum type, int dest, int tag) {
  MPI_Datatype t = type_of(type, "Isend");
  if (t == MPI_DATATYPE_NULL) return ICET_COMM_REQUEST_NULL;
  MPI_Request r = MPI_REQUEST_NULL;
  MPI_Isend(buf, count, t, dest, tag, mpi(self), &r);
  return request_of(r);
}

IceTCommRequest irecv(IceTCommunicator self, void* buf, int count, IceTEnum type, int src, int tag) {
  MPI_Datatype t = type_of(type, "Irecv");
  if (t == MPI_DATATYPE_NULL) return ICET_COMM_REQUEST_NULL;
  MPI_Request r = MPI_REQUEST_NULL;
  MPI_Irecv(buf, count, t, src, tag, mpi(self), &r);
  return request_of(r);
}

MPI_Request* mpi_request(IceTCommRequest request, const char* function) {
  if (request == ICET_COMM_REQUEST_NULL) return nullptr;
  if (request->magic_number != kRequestMagic) {
    fail(function, "not a request of this communicator");
    return nullptr;
  }
  return static_cast<MPI_Request*>(request->internals);
}

void release(IceTCommRequest* request) {
  delete static_cast<MPI_Request*>((*request)->internals);
  delete *request;
  *request = ICET_COMM_REQUEST_NULL;
}

void wait(IceTCommunicator, IceTCommRequest* request) {
  if (request == nullptr) return;
  MPI_Request* r = mpi_request(*request, "Wait");
  if (r == nullptr) return;
  MPI_Wait(r, MPI_STATUS_IGNORE);
  release(request);
}

int waitany(IceTCommunicator, int count, IceTCommRequest* requests) {
  if (count <= 0 || requests == nullptr) return -1;
  auto* mpi_requests = new MPI_Request[static_cast<std::size_t>(count)];
  for (int i = 0; i < count; ++i) {
    MPI_Request* r = mpi_request(requests[i], "Waitany");
    mpi_requests[i] = r ? *r : MPI_REQUEST_NULL;
  }
  int index = MPI_UNDEFINED;
  MPI_Waitany(count, mpi_requests, &index, MPI_STATUS_IGNORE);
  delete[] mpi_requests;
  if (index == MPI_UNDEFINED) return -1;
  release(&requests[index]);
  return index;
}

int size(IceTCommunicator self) {
  int n = 0;
  MPI_Comm_size(mpi(self), &n);
  return n;
}

int rank(IceTCommunicator self) {
  int r = 0;
  MPI_Comm_rank(mpi(self), &r);
  return r;
}

IceTCommunicator make(MPI_Comm owned) {
  auto* comm = new IceTCommunicatorStruct{};
  comm->Duplicate = duplicate;
  comm->Destroy = destroy;
  comm->Subset = subset;
  comm->Barrier = barrier;
  comm->Send = send;
  comm->Recv = recv;
  comm->Sendrecv = sendrecv;
  comm->Gather = gather;
  comm->Gatherv = gatherv;
  comm->Allgather = allgather;
  comm->Alltoall = alltoall;
  comm->Isend = isend;
  comm->Irecv = irecv;
  comm->Wait = wait;
  comm->Waitany = waitany;
  comm->Comm_size = size;
  comm->Comm_rank = rank;
  comm->data = new MPI_Comm(owned);
  return comm;
}

}  // namespace

extern "C" {

IceTCommunicator icetCreateMPICommunicator(MPI_Comm mpi_comm) {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized) {
    fail("icetCreateMPICommunicator", "MPI is not initialised");
    return ICET_COMM_NULL;
  }
  if (mpi_comm == MPI_COMM_NULL) return ICET_COMM_NULL;
  MPI_Comm dup = MPI_COMM_NULL;
  MPI_Comm_dup(mpi_comm, &dup);
  return make(dup);
}

void icetDestroyMPICommunicator(IceTCommunicator comm) {
  if (comm != ICET_COMM_NULL) comm->Destroy(comm);
}

}  // extern "C"
