// A WebSocket to the bridge (Foxglove WebSocket protocol): subscribes to every channel the
// bridge offers (unless told not to: the outbox's worker only publishes), decodes CDR with
// the channel's ros2msg schema, and publishes the page's input as JSON on channels it
// advertises (the bridge checks them all), or hands it to the page's outbox.
import { FoxgloveClient } from '@foxglove/ws-protocol';
import { parse as parseDefinition } from '@foxglove/rosmsg';
import { MessageReader } from '@foxglove/rosmsg2-serialization';

const encoder = new TextEncoder();

export class Connection {
  constructor(url, { subscribe = true, outbox = null } = {}) {
    this.url = url;
    this.subscribeAll = subscribe;
    this.outbox = outbox;
    this.handlers = new Map();      // topic -> [fn(message)]
    this.channels = new Map();      // server channel id -> {topic, reader}
    this.subscriptions = new Map(); // subscription id -> channel
    this.outgoing = new Map();      // topic -> client channel id
    this.canPublish = false;
    this.state = 'connecting';
    this.onState = () => {};
    this.received = 0;
  }

  on(topic, fn) {
    if (!this.handlers.has(topic)) this.handlers.set(topic, []);
    this.handlers.get(topic).push(fn);
  }

  open() {
    const ws = new WebSocket(this.url, ['foxglove.sdk.v1', FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
    this.ws = ws;
    this.client = new FoxgloveClient({ ws });
    this.client.on('open', () => this.#setState('open'));
    this.client.on('close', () => { this.canPublish = false; this.#setState('closed'); });
    this.client.on('error', () => {});
    this.client.on('serverInfo', (info) => {
      this.canPublish = (info.capabilities || []).includes('clientPublish');
      this.#setState('ready');
    });
    this.client.on('advertise', (channels) => channels.forEach((c) => this.#subscribe(c)));
    this.client.on('message', ({ subscriptionId, data }) => this.#receive(subscriptionId, data));
  }

  close() { if (this.ws) this.ws.close(); }

  // Bytes handed to the socket and not yet sent.
  backlog() { return this.ws ? this.ws.bufferedAmount : 0; }

  #setState(state) { this.state = state; this.onState(state); }

  #subscribe(channel) {
    if (!this.subscribeAll) return;
    if (channel.encoding !== 'cdr' || channel.schemaEncoding !== 'ros2msg') return;
    const reader = new MessageReader(parseDefinition(channel.schema, { ros2: true }));
    const entry = { topic: channel.topic, reader };
    this.channels.set(channel.id, entry);
    this.subscriptions.set(this.client.subscribe(channel.id), entry);
  }

  #receive(subscriptionId, data) {
    const entry = this.subscriptions.get(subscriptionId);
    if (!entry) return;
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    let message;
    try { message = entry.reader.readMessage(bytes); } catch { return; }
    this.received += 1;
    for (const fn of this.handlers.get(entry.topic) || []) fn(message);
  }

  // Publish ``text`` (JSON in the shape of the ROS message) on ``topic``.
  publishText(topic, schemaName, text) {
    if (this.outbox) return this.outbox.publishText(topic, schemaName, text);
    if (!this.canPublish || this.state !== 'ready') return false;
    let id = this.outgoing.get(topic);
    if (id === undefined) {
      id = this.client.advertise({ topic, encoding: 'json', schemaName });
      this.outgoing.set(topic, id);
    }
    this.client.sendMessage(id, encoder.encode(text));
    return true;
  }

  publish(topic, schemaName, message) {
    return this.publishText(topic, schemaName, JSON.stringify(message));
  }
}
