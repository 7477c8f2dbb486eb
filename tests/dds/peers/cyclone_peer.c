/* A ROS 2-shaped DDS peer on Debian's Cyclone DDS, for aiorobo's interop tests.
 *
 * usage: cyclone_peer MODE DOMAIN [COUNT]
 *   talker          publish std_msgs/String "c says N" on rt/chatter every 20 ms, N from 0, once
 *                   a reader is matched (like a ROS talker), as node /c_peer (ros_discovery_info)
 *   listener        print the data of COUNT std_msgs/String samples taken from rt/chatter
 *   image_talker    publish COUNT 640x480 rgb8 sensor_msgs/Image on rt/image (pixel i = i % 251)
 *   image_listener  print "WxH encoding size checksum" of COUNT images from rt/image
 *   lossy_talker    a best-effort, volatile writer on rt/lossy; prints the incompatible-QoS
 *                   count once it is refused
 *   server          an AddTwoInts server on /add_two_ints in rmw_cyclonedds's header layout
 *   client          call /add_two_ints with a=COUNT, b=2 and print the sum
 *   silent_server   an AddTwoInts server on /add_two_ints that takes requests and never answers
 * Configuration comes from CYCLONEDDS_URI (the tests' loopback-only one). Every line printed
 * is flushed; the peer runs until it is done or killed.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "dds/dds.h"
#include "ros_types.h"

#define CHECK(x) do { if ((x) < 0) { fprintf(stderr, "%s failed: %s\n", #x, dds_strretcode(x)); exit(2); } } while (0)

static dds_entity_t pp;
static const char *STRING_HASH = "typehash=RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18;";

static dds_qos_t *ros_qos(int reliable, int depth, const char *user_data)
{
  dds_qos_t *q = dds_create_qos();
  dds_qset_reliability(q, reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_writer_data_lifecycle(q, false);
  if (user_data)
    dds_qset_userdata(q, user_data, strlen(user_data));
  return q;
}

static void announce_node(const char *name, dds_entity_t *entities, int n, int *is_writer)
{
  dds_qos_t *q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_entity_t topic = dds_create_topic(pp, &rmw_dds_common_msg_dds__ParticipantEntitiesInfo__desc, "ros_discovery_info", NULL, NULL);
  CHECK(topic);
  dds_entity_t wr = dds_create_writer(pp, topic, q, NULL);
  CHECK(wr);
  dds_delete_qos(q);
  static rmw_dds_common_msg_dds__Gid_ readers[8], writers[8];
  int nr = 0, nw = 0;
  for (int i = 0; i < n; i++) {
    dds_guid_t g;
    CHECK(dds_get_guid(entities[i], &g));
    if (is_writer[i]) memcpy(writers[nw++].data, g.v, 16); else memcpy(readers[nr++].data, g.v, 16);
  }
  rmw_dds_common_msg_dds__NodeEntitiesInfo_ node;
  memset(&node, 0, sizeof node);
  strcpy(node.node_namespace, "/");
  snprintf(node.node_name, sizeof node.node_name, "%s", name);
  node.reader_gid_seq._buffer = readers; node.reader_gid_seq._length = node.reader_gid_seq._maximum = (uint32_t)nr;
  node.writer_gid_seq._buffer = writers; node.writer_gid_seq._length = node.writer_gid_seq._maximum = (uint32_t)nw;
  node.reader_gid_seq._release = node.writer_gid_seq._release = false;
  rmw_dds_common_msg_dds__ParticipantEntitiesInfo_ info;
  dds_guid_t pg;
  CHECK(dds_get_guid(pp, &pg));
  memcpy(info.gid.data, pg.v, 16);
  info.node_entities_info_seq._buffer = &node;
  info.node_entities_info_seq._length = info.node_entities_info_seq._maximum = 1;
  info.node_entities_info_seq._release = false;
  CHECK(dds_write(wr, &info));
}

static void wait_matched_writer(dds_entity_t wr)
{
  dds_publication_matched_status_t st;
  do { dds_sleepfor(DDS_MSECS(10)); CHECK(dds_get_publication_matched_status(wr, &st)); } while (st.current_count == 0);
}

/* a writer (or reader) of the topic NAME of type DESC with the QoS Q, which it deletes */
static dds_entity_t endpoint(const dds_topic_descriptor_t *desc, const char *name, int writer, dds_qos_t *q)
{
  dds_entity_t topic = dds_create_topic(pp, desc, name, NULL, NULL);
  CHECK(topic);
  dds_entity_t e = writer ? dds_create_writer(pp, topic, q, NULL) : dds_create_reader(pp, topic, q, NULL);
  CHECK(e);
  dds_delete_qos(q);
  return e;
}

/* the next valid sample RD takes (polling every 5 ms); hand it back with dds_return_loan */
static void *take_next(dds_entity_t rd, void **samples)
{
  for (;;) {
    dds_sample_info_t info;
    samples[0] = NULL;
    int n = dds_take(rd, samples, &info, 1, 1);
    CHECK(n);
    if (n == 1 && info.valid_data) return samples[0];
    if (n > 0) dds_return_loan(rd, samples, n); else dds_sleepfor(DDS_MSECS(5));
  }
}

static void talker(void)
{
  dds_entity_t wr = endpoint(&std_msgs_msg_dds__String__desc, "rt/chatter", 1, ros_qos(1, 10, STRING_HASH));
  int w = 1;
  announce_node("c_peer", &wr, 1, &w);
  printf("ready\n"); fflush(stdout);
  wait_matched_writer(wr);
  printf("matched\n"); fflush(stdout);
  char text[64];
  for (int i = 0; i < 3000; i++) {
    snprintf(text, sizeof text, "c says %d", i);
    std_msgs_msg_dds__String_ msg = { text };
    CHECK(dds_write(wr, &msg));
    dds_sleepfor(DDS_MSECS(20));
  }
}

static void listener(int count)
{
  dds_entity_t rd = endpoint(&std_msgs_msg_dds__String__desc, "rt/chatter", 0, ros_qos(1, 10, STRING_HASH));
  int w = 0;
  announce_node("c_listener", &rd, 1, &w);
  printf("ready\n"); fflush(stdout);
  for (int got = 0; got < count; got++) {
    void *samples[1];
    printf("%s\n", ((std_msgs_msg_dds__String_ *)take_next(rd, samples))->data); fflush(stdout);
    dds_return_loan(rd, samples, 1);
  }
}

static void image_talker(int count)
{
  dds_entity_t wr = endpoint(&sensor_msgs_msg_dds__Image__desc, "rt/image", 1, ros_qos(1, 5, NULL));
  printf("ready\n"); fflush(stdout);
  wait_matched_writer(wr);
  dds_sleepfor(DDS_MSECS(500)); /* a reader that matched late still gets every image */
  uint32_t size = 640 * 480 * 3;
  uint8_t *pixels = malloc(size);
  for (uint32_t i = 0; i < size; i++) pixels[i] = (uint8_t)(i % 251);
  for (int i = 0; i < count; i++) {
    sensor_msgs_msg_dds__Image_ im;
    memset(&im, 0, sizeof im);
    im.header.stamp.sec = i; im.header.frame_id = "camera";
    im.height = 480; im.width = 640; im.encoding = "rgb8"; im.step = 640 * 3;
    im.data._buffer = pixels; im.data._length = im.data._maximum = size; im.data._release = false;
    CHECK(dds_write(wr, &im));
    dds_sleepfor(DDS_MSECS(50));
  }
  printf("sent %d\n", count); fflush(stdout);
  dds_sleepfor(DDS_SECS(30));
}

static void image_listener(int count)
{
  dds_entity_t rd = endpoint(&sensor_msgs_msg_dds__Image__desc, "rt/image", 0, ros_qos(1, 5, NULL));
  printf("ready\n"); fflush(stdout);
  for (int got = 0; got < count; got++) {
    void *samples[1];
    sensor_msgs_msg_dds__Image_ *im = take_next(rd, samples);
    uint64_t sum = 0;
    for (uint32_t i = 0; i < im->data._length; i++) sum += im->data._buffer[i] * (uint64_t)(i % 7 + 1);
    printf("%ux%u %s %s %u %llu\n", im->width, im->height, im->encoding, im->header.frame_id,
           im->data._length, (unsigned long long)sum);
    fflush(stdout);
    dds_return_loan(rd, samples, 1);
  }
}

static void lossy_talker(void)
{
  dds_entity_t wr = endpoint(&std_msgs_msg_dds__String__desc, "rt/lossy", 1, ros_qos(0, 5, STRING_HASH));
  CHECK(dds_set_status_mask(wr, DDS_OFFERED_INCOMPATIBLE_QOS_STATUS));
  printf("ready\n"); fflush(stdout);
  dds_offered_incompatible_qos_status_t st;
  do {
    std_msgs_msg_dds__String_ msg = { "lossy" };
    CHECK(dds_write(wr, &msg));
    dds_sleepfor(DDS_MSECS(20));
    CHECK(dds_get_offered_incompatible_qos_status(wr, &st));
  } while (st.total_count == 0);
  dds_publication_matched_status_t m;
  CHECK(dds_get_publication_matched_status(wr, &m));
  printf("incompatible %u policy %u matched %u\n", st.total_count, st.last_policy_id, m.current_count);
  fflush(stdout);
  dds_sleepfor(DDS_SECS(30));
}

static const dds_topic_descriptor_t *const REQUEST = &example_interfaces_srv_dds__AddTwoInts_Request__desc;
static const dds_topic_descriptor_t *const REPLY = &example_interfaces_srv_dds__AddTwoInts_Response__desc;

static void server(int silent)
{
  dds_entity_t rd = endpoint(REQUEST, "rq/add_two_intsRequest", 0, ros_qos(1, 10, "serviceid=c.1;"));
  dds_entity_t wr = endpoint(REPLY, "rr/add_two_intsReply", 1, ros_qos(1, 10, "serviceid=c.1;"));
  dds_entity_t ents[2] = { rd, wr }; int w[2] = { 0, 1 };
  announce_node("c_server", ents, 2, w);
  printf("ready\n"); fflush(stdout);
  for (;;) {
    void *samples[1];
    example_interfaces_srv_dds__AddTwoInts_Request_ *req = take_next(rd, samples);
    if (silent) {
      printf("took seq %lld\n", (long long)req->sequence_number_); fflush(stdout);
    } else {
      example_interfaces_srv_dds__AddTwoInts_Response_ resp = { req->client_id_, req->sequence_number_, req->a + req->b };
      dds_sleepfor(DDS_MSECS(50)); /* let the client's reply reader be matched */
      CHECK(dds_write(wr, &resp));
      printf("served %lld+%lld seq %lld\n", (long long)req->a, (long long)req->b, (long long)req->sequence_number_);
      fflush(stdout);
    }
    dds_return_loan(rd, samples, 1);
  }
}

static void client(int a)
{
  dds_entity_t wr = endpoint(REQUEST, "rq/add_two_intsRequest", 1, ros_qos(1, 10, "clientid=c.2;"));
  dds_entity_t rd = endpoint(REPLY, "rr/add_two_intsReply", 0, ros_qos(1, 10, "clientid=c.2;"));
  dds_instance_handle_t me;
  CHECK(dds_get_instance_handle(wr, &me));
  wait_matched_writer(wr);
  dds_subscription_matched_status_t sm;
  do { dds_sleepfor(DDS_MSECS(10)); CHECK(dds_get_subscription_matched_status(rd, &sm)); } while (sm.current_count == 0);
  dds_sleepfor(DDS_MSECS(100));
  example_interfaces_srv_dds__AddTwoInts_Request_ req = { me, 7, a, 2 };
  CHECK(dds_write(wr, &req));
  for (;;) {
    void *samples[1];
    example_interfaces_srv_dds__AddTwoInts_Response_ *resp = take_next(rd, samples);
    int mine = resp->client_id_ == me && resp->sequence_number_ == 7;
    if (mine) { printf("sum %lld\n", (long long)resp->sum); fflush(stdout); }
    dds_return_loan(rd, samples, 1);
    if (mine) return;
  }
}

int main(int argc, char **argv)
{
  if (argc < 3) { fprintf(stderr, "usage: %s MODE DOMAIN [COUNT]\n", argv[0]); return 2; }
  const char *mode = argv[1];
  int count = argc > 3 ? atoi(argv[3]) : 5;
  dds_qos_t *q = dds_create_qos();
  dds_qset_userdata(q, "enclave=/;", 10);
  pp = dds_create_participant((dds_domainid_t)atoi(argv[2]), q, NULL);
  CHECK(pp);
  if (!strcmp(mode, "talker")) talker();
  else if (!strcmp(mode, "listener")) listener(count);
  else if (!strcmp(mode, "image_talker")) image_talker(count);
  else if (!strcmp(mode, "image_listener")) image_listener(count);
  else if (!strcmp(mode, "lossy_talker")) lossy_talker();
  else if (!strcmp(mode, "server")) server(0);
  else if (!strcmp(mode, "silent_server")) server(1);
  else if (!strcmp(mode, "client")) client(count);
  else { fprintf(stderr, "unknown mode %s\n", mode); return 2; }
  dds_delete(pp);
  return 0;
}
