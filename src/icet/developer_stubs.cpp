// The developer functions of IceT's Core library that this library does not implement: IceT's own
// strategies, sparse images, image buffers, matrices and communication wrappers, which only IceT's
// internals and its tests call. Each is exported under its name, so that a client that links one
// still loads, and a call raises an ICET_INVALID_OPERATION error naming the function and returns
// zero (a null pointer, a null image). The list is Debian's IceT 2.2 Core library's exports less
// the functions of IceT.h and of icet_dev.hpp, which are implemented.
#include "icet/context.hpp"

#define SORTLAST_ICET_DEVELOPER_FUNCTIONS(X) \
  X(icetAutomaticCompose) \
  X(icetBswapCompose) \
  X(icetBswapFoldingCompose) \
  X(icetClearImage) \
  X(icetClearImageTrueBackground) \
  X(icetClearSparseImage) \
  X(icetCommAllgather) \
  X(icetCommAlltoall) \
  X(icetCommBarrier) \
  X(icetCommDuplicate) \
  X(icetCommGather) \
  X(icetCommGatherv) \
  X(icetCommIrecv) \
  X(icetCommIsend) \
  X(icetCommRank) \
  X(icetCommRecv) \
  X(icetCommSend) \
  X(icetCommSendrecv) \
  X(icetCommSize) \
  X(icetCommSubset) \
  X(icetCommWait) \
  X(icetCommWaitall) \
  X(icetCommWaitany) \
  X(icetComposite) \
  X(icetCompressImage) \
  X(icetCompressSubImage) \
  X(icetCompressedComposite) \
  X(icetCompressedCompressedComposite) \
  X(icetCompressedSubComposite) \
  X(icetDebugBreak) \
  X(icetDecompressImage) \
  X(icetDecompressImageCorrectBackground) \
  X(icetDecompressSubImage) \
  X(icetDecompressSubImageCorrectBackground) \
  X(icetDirectCompose) \
  X(icetFindMyRankInGroup) \
  X(icetFindRankInGroup) \
  X(icetGetCommunicator) \
  X(icetGetCompressedTileImage) \
  X(icetGetEnv) \
  X(icetGetInterlaceOffset) \
  X(icetGetState) \
  X(icetGetStateBufferImage) \
  X(icetGetStateBufferSparseImage) \
  X(icetGetStatePointerImage) \
  X(icetGetTileImage) \
  X(icetGetViewportProject) \
  X(icetImageAdjustForInput) \
  X(icetImageAdjustForOutput) \
  X(icetImageAssignBuffer) \
  X(icetImageBufferSize) \
  X(icetImageBufferSizeType) \
  X(icetImageClearAroundRegion) \
  X(icetImageCopyPixels) \
  X(icetImageCopyRegion) \
  X(icetImageCorrectBackground) \
  X(icetImageEqual) \
  X(icetImageGetColorConstVoid) \
  X(icetImageGetColorVoid) \
  X(icetImageGetDepthConstVoid) \
  X(icetImageGetDepthVoid) \
  X(icetImagePackageForSend) \
  X(icetImagePointerAssignBuffer) \
  X(icetImagePointerBufferSize) \
  X(icetImageSetDimensions) \
  X(icetImageUnpackageFromReceive) \
  X(icetIntersectViewports) \
  X(icetInvokeSingleImageStrategy) \
  X(icetInvokeStrategy) \
  X(icetMatrixCopy) \
  X(icetMatrixFrustum) \
  X(icetMatrixIdentity) \
  X(icetMatrixInverse) \
  X(icetMatrixInverseTranspose) \
  X(icetMatrixMultiply) \
  X(icetMatrixMultiplyRotate) \
  X(icetMatrixMultiplyScale) \
  X(icetMatrixMultiplyTranslate) \
  X(icetMatrixOrtho) \
  X(icetMatrixPostMultiply) \
  X(icetMatrixRotate) \
  X(icetMatrixScale) \
  X(icetMatrixTranslate) \
  X(icetMatrixTranspose) \
  X(icetMatrixVectorMultiply) \
  X(icetProjectTile) \
  X(icetPutEnv) \
  X(icetRadixkCompose) \
  X(icetRadixkPartitionLookupUnitTest) \
  X(icetRadixkTelescopeSendReceiveTest) \
  X(icetRadixkrCompose) \
  X(icetRadixkrPartitionLookupUnitTest) \
  X(icetReduceCompose) \
  X(icetRenderTransferFullImages) \
  X(icetRenderTransferSparseImages) \
  X(icetRetrieveStateImage) \
  X(icetSendRecvLargeMessages) \
  X(icetSequentialCompose) \
  X(icetSingleImageCollect) \
  X(icetSingleImageCompose) \
  X(icetSingleImageStrategyNameFromEnum) \
  X(icetSingleImageStrategyValid) \
  X(icetSnprintf) \
  X(icetSparseImageAssignBuffer) \
  X(icetSparseImageBufferSize) \
  X(icetSparseImageBufferSizeType) \
  X(icetSparseImageCopyPixels) \
  X(icetSparseImageEqual) \
  X(icetSparseImageGetColorFormat) \
  X(icetSparseImageGetCompressedBufferSize) \
  X(icetSparseImageGetDepthFormat) \
  X(icetSparseImageGetHeight) \
  X(icetSparseImageGetNumPixels) \
  X(icetSparseImageGetWidth) \
  X(icetSparseImageInterlace) \
  X(icetSparseImageIsNull) \
  X(icetSparseImageNull) \
  X(icetSparseImagePackageForSend) \
  X(icetSparseImageSetDimensions) \
  X(icetSparseImageSplit) \
  X(icetSparseImageSplitPartitionNumPixels) \
  X(icetSparseImageUnpackageFromReceive) \
  X(icetSplitCompose) \
  X(icetStateCopy) \
  X(icetStateCreate) \
  X(icetStateDestroy) \
  X(icetStateDump) \
  X(icetStateResetTiming) \
  X(icetStateSetDefaults) \
  X(icetStrategyNameFromEnum) \
  X(icetStrategySupportsOrdering) \
  X(icetStrategyValid) \
  X(icetTreeCompose) \
  X(icetTypeWidth) \
  X(icetVtreeCompose)


#define SORTLAST_ICET_STUB(name)                                                          \
  extern "C" void* name() {                                                               \
    sortlast::icet::not_implemented(#name, "this IceT developer function");               \
    return nullptr;                                                                       \
  }
SORTLAST_ICET_DEVELOPER_FUNCTIONS(SORTLAST_ICET_STUB)
