# The viewer's server side: message validation (no sockets), and the whole server path end to
# end over loopback with a synthetic frame source in place of the ranks.
sortlast_add_unit_test(view_messages_test messages_test.cpp)
target_link_libraries(view_messages_test PRIVATE sortlast_view)
